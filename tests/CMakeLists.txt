include(GoogleTest)
set(CROWNPREP_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
get_filename_component(CROWNPREP_SHARED_DATA_DIR ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)

# The sample cases the app and GUI tests read (seeds 1-3), generated once per test run by the
# crownprep binary: a CTest fixture, so each test process does not make its own.
set(CROWNPREP_TEST_SAMPLE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture_samples)
foreach(seed 1 2 3)
    add_test(NAME sample_case_seed_${seed}
             COMMAND crownprep sample --out ${CROWNPREP_TEST_SAMPLE_DIR}/sample-seed-${seed} --seed ${seed} --force)
    set_tests_properties(sample_case_seed_${seed} PROPERTIES FIXTURES_SETUP sample_cases LABELS app)
endforeach()

function(crownprep_add_test_exe name label)
    add_executable(${name} ${ARGN})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE
        CROWNPREP_TEST_DATA_DIR="${CROWNPREP_TEST_DATA_DIR}"
        CROWNPREP_SHARED_DATA_DIR="${CROWNPREP_SHARED_DATA_DIR}"
        CROWNPREP_TEST_SAMPLE_DIR="${CROWNPREP_TEST_SAMPLE_DIR}"
        CROWNPREP_BINARY="$<TARGET_FILE:crownprep>")
    crownprep_set_warnings(${name})
    set(fixture_props)
    if(NOT label STREQUAL "geometry")
        set(fixture_props FIXTURES_REQUIRED sample_cases)
    endif()
    # DISCOVERY_TIMEOUT before PROPERTIES: after it, it would end the property list and drop the
    # fixture requirement (the sample cases would be made after the tests that read them).
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label} ${fixture_props})
endfunction()

# Geometry: every *_test.cpp under tests/geometry in one executable.
file(GLOB_RECURSE GEOMETRY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/geometry/*_test.cpp)
crownprep_add_test_exe(crownprep_geometry_tests geometry ${GEOMETRY_TESTS} fixtures/fixtures.cpp)
target_link_libraries(crownprep_geometry_tests PRIVATE crownprep_geometry GTest::gtest_main ZLIB::ZLIB)

# App (case file, CLI): headless.
file(GLOB_RECURSE APP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*_test.cpp)
list(FILTER APP_TESTS EXCLUDE REGEX "_(gl|gui)_test\\.cpp$")
crownprep_add_test_exe(crownprep_app_tests app ${APP_TESTS} fixtures/fixtures.cpp)
target_link_libraries(crownprep_app_tests PRIVATE crownprep_cli GTest::gtest_main nlohmann_json::nlohmann_json)
# Sample-case outputs the CLI pipeline tests share across their processes (cli_pipeline_test.cpp).
target_compile_definitions(crownprep_app_tests PRIVATE
    CROWNPREP_TEST_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/test_cache")
add_dependencies(crownprep_app_tests crownprep)

if(CROWNPREP_BUILD_GUI)
    # The window's logic (tools, plan view, playback) without a window: no display needed.
    file(GLOB_RECURSE GUI_LOGIC_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*_gui_test.cpp)
    if(GUI_LOGIC_TESTS)
        crownprep_add_test_exe(crownprep_gui_logic_tests app ${GUI_LOGIC_TESTS} fixtures/fixtures.cpp)
        target_link_libraries(crownprep_gui_logic_tests PRIVATE crownprep_gui GTest::gtest_main)
        add_dependencies(crownprep_gui_logic_tests crownprep)
    endif()
    file(GLOB_RECURSE GL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*_test.cpp
        ${CMAKE_CURRENT_SOURCE_DIR}/app/*_gl_test.cpp)
    if(GL_TESTS)
        crownprep_add_test_exe(crownprep_gl_tests gl ${GL_TESTS} fixtures/fixtures.cpp)
        target_link_libraries(crownprep_gl_tests PRIVATE crownprep_gui GTest::gtest_main)
        add_dependencies(crownprep_gl_tests crownprep)
    endif()
endif()

# Packaging: every header and library the build used comes from a package the list installs.
add_test(NAME debian_packages COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_debian_packages.sh ${PROJECT_BINARY_DIR}
         ${PROJECT_SOURCE_DIR}/scripts/debian-packages.txt)
add_test(NAME debian_packages_detects_a_missing_one
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_packages_detects_missing.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(debian_packages debian_packages_detects_a_missing_one PROPERTIES LABELS packaging TIMEOUT 600)

# Layering: geometry/ never includes GL, GLFW, ImGui, glm, render/ or app/; render/ no GLFW or ImGui.
add_test(NAME layering COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS geometry)

if(CROWNPREP_BUILD_BENCHMARKS)
    find_package(benchmark REQUIRED)
    file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cpp)
    foreach(src ${BENCH_SOURCES})
        get_filename_component(bench_name ${src} NAME_WE)
        add_executable(${bench_name} ${src} fixtures/fixtures.cpp)
        target_include_directories(${bench_name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
        target_link_libraries(${bench_name} PRIVATE crownprep_geometry benchmark::benchmark)
        target_compile_definitions(${bench_name} PRIVATE
            CROWNPREP_TEST_DATA_DIR="${CROWNPREP_TEST_DATA_DIR}"
            CROWNPREP_SHARED_DATA_DIR="${CROWNPREP_SHARED_DATA_DIR}")
        if(bench_name MATCHES "^gl_" AND CROWNPREP_BUILD_GUI)
            target_link_libraries(${bench_name} PRIVATE crownprep_gui)
        elseif(bench_name MATCHES "^gl_")
            set_target_properties(${bench_name} PROPERTIES EXCLUDE_FROM_ALL ON)
        endif()
        crownprep_set_warnings(${bench_name})
    endforeach()
    # The DICOM benchmark times GDCM's plain gdcm::ImageReader loop beside our reader.
    target_link_libraries(dicom_read_bench PRIVATE gdcmMSFF)
    # The laser benchmark times nlohmann's DOM parse of PATH.json beside our pull reader.
    target_link_libraries(laser_bench PRIVATE nlohmann_json::nlohmann_json)
endif()
