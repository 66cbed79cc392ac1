# crownprep_case: the case file and the pipeline of stages (geometry only), driven by GUI and CLI.
file(GLOB_RECURSE CROWNPREP_CASE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/case/*.cpp)
add_library(crownprep_case STATIC ${CROWNPREP_CASE_SOURCES})
add_library(crownprep::case ALIAS crownprep_case)
target_include_directories(crownprep_case PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crownprep_case PUBLIC crownprep_geometry nlohmann_json::nlohmann_json)
crownprep_set_warnings(crownprep_case)
include(EmbedAssets)
file(GLOB_RECURSE CROWNPREP_ASSET_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/*.json)
crownprep_embed_assets(crownprep_case FILES ${CROWNPREP_ASSET_FILES} BASE ${PROJECT_SOURCE_DIR}/assets)

# crownprep_cli: the subcommands that never need a display.
file(GLOB_RECURSE CROWNPREP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_library(crownprep_cli STATIC ${CROWNPREP_CLI_SOURCES})
target_include_directories(crownprep_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crownprep_cli PUBLIC crownprep_case)
crownprep_set_warnings(crownprep_cli)

set(CROWNPREP_APP_LIBS crownprep_cli)
if(CROWNPREP_BUILD_GUI)
    # crownprep_gui: the window (GLFW + ImGui + render) and the offscreen `render` subcommand.
    file(GLOB_RECURSE CROWNPREP_GUI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gui/*.cpp)
    add_library(crownprep_gui STATIC ${CROWNPREP_GUI_SOURCES})
    target_include_directories(crownprep_gui PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(crownprep_gui PUBLIC crownprep_case crownprep_render glfw PkgConfig::IMGUI
        PkgConfig::STB PkgConfig::EPOXY)
    target_compile_definitions(crownprep_gui PUBLIC CROWNPREP_HAVE_GUI=1
        CROWNPREP_ASSET_DIR="${PROJECT_SOURCE_DIR}/assets")
    crownprep_set_warnings(crownprep_gui)
    list(APPEND CROWNPREP_APP_LIBS crownprep_gui)
endif()

add_executable(crownprep main.cpp)
target_link_libraries(crownprep PRIVATE ${CROWNPREP_APP_LIBS})
crownprep_set_warnings(crownprep)
