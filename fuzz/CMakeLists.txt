# Fuzz harnesses for every reader of outside data (fuzz/README.md). One source per harness
# (NAME_fuzz.cpp, defining LLVMFuzzerTestOneInput), two ways to drive it:
#   replay    (default; any compiler): linked with fuzz/replay_driver.cpp, which replays the seeds
#             and mutates them at random for a few seconds. CTest runs each (label fuzz).
#   libfuzzer (clang; scripts/fuzz.sh): linked with -fsanitize=fuzzer for coverage-guided runs. The
#             readers are compiled into a small library of their own here, so the instrumented
#             build compiles tens of files, not the whole geometry library.

set(CROWNPREP_FUZZ_ENGINE "replay" CACHE STRING "How the fuzz harnesses are driven: replay or libfuzzer")
set_property(CACHE CROWNPREP_FUZZ_ENGINE PROPERTY STRINGS replay libfuzzer)
set(CROWNPREP_FUZZ_SECONDS 4 CACHE STRING "Seconds of random mutation per harness in the CTest run")

get_filename_component(CROWNPREP_FUZZ_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)
set(D ${CROWNPREP_FUZZ_SHARED_DATA})
set(C ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

# Seeds per harness: our generated ones, then the real and bad-input files of ../shared/data
# (read from there; absent folders are skipped). Max input length in bytes after the name.
set(FUZZ_HARNESSES stl ply obj off gltf mesh_file nrrd nifti dicom case cli_json)
set(FUZZ_stl_SEEDS ${C}/stl ${D}/mesh_badinput/assimp/STL ${D}/mesh_badinput/numpy-stl
    ${D}/mesh_badinput/trimesh ${D}/molaR/molaR_Tooth.stl)
set(FUZZ_ply_SEEDS ${C}/ply ${D}/mesh_badinput/assimp/PLY ${D}/mesh_badinput/trimesh/empty.ply)
set(FUZZ_obj_SEEDS ${C}/obj ${D}/mesh_badinput/trimesh ${D}/sjtu_teethrecon/per_tooth)
set(FUZZ_off_SEEDS ${C}/off ${D}/mesh_badinput/assimp/OFF)
set(FUZZ_gltf_SEEDS ${C}/gltf)
set(FUZZ_mesh_file_SEEDS ${C}/mesh_file ${D}/mesh_badinput)
set(FUZZ_nrrd_SEEDS ${C}/nrrd)
set(FUZZ_nifti_SEEDS ${C}/nifti)
set(FUZZ_dicom_SEEDS ${C}/dicom ${D}/pydicom_testfiles ${D}/dicom2nifti_series/failing)
# CTest leaves out pydicom's compressed files: mutated JPEG 2000 codestreams corrupt the heap
# inside OpenJPEG (GDCM's codec; README "Known third-party findings"), which no fix of ours
# reaches, and a time-bounded run would then fail or pass with the machine's speed.
set(FUZZ_dicom_CTEST_SEEDS ${C}/dicom ${D}/dicom2nifti_series/failing)
set(FUZZ_case_SEEDS ${C}/case)
set(FUZZ_cli_json_SEEDS ${C}/cli_json)
set(FUZZ_script_SEEDS ${C}/script)
# Mesh inputs up to 64 KiB: the real meshes among the seeds are cut there (their headers and first
# thousands of elements are what matters; whole 200 KB meshes made each run 100 times slower).
foreach(h stl ply obj off mesh_file)
    set(FUZZ_${h}_MAX_LEN 65536)
endforeach()
set(FUZZ_gltf_MAX_LEN 65536)
set(FUZZ_nrrd_MAX_LEN 16384)
set(FUZZ_nifti_MAX_LEN 16384)
set(FUZZ_dicom_MAX_LEN 65536)
set(FUZZ_case_MAX_LEN 16384)
set(FUZZ_cli_json_MAX_LEN 16384)
set(FUZZ_script_MAX_LEN 4096)

# The window's script: with the real tools' table in GUI builds (replay driver); the libFuzzer
# build has no GUI and links the parser alone (script_fuzz.cpp).
if((CROWNPREP_BUILD_GUI AND CROWNPREP_FUZZ_ENGINE STREQUAL "replay") OR
   CROWNPREP_FUZZ_ENGINE STREQUAL "libfuzzer")
    list(APPEND FUZZ_HARNESSES script)
endif()

if(CROWNPREP_FUZZ_ENGINE STREQUAL "libfuzzer")
    # What the harnesses reach, instrumented: geometry/core, geometry/io, the volume readers, the
    # JSON readers of the CLI and the case file.
    set(S ${PROJECT_SOURCE_DIR})
    file(GLOB FUZZ_READER_SOURCES ${S}/geometry/core/*.cpp ${S}/geometry/io/*.cpp)
    list(APPEND FUZZ_READER_SOURCES
        ${S}/geometry/volume/volume.cpp ${S}/geometry/volume/volume_file.cpp ${S}/geometry/volume/voxel_buffer.cpp
        ${S}/geometry/volume/dicom_series.cpp ${S}/geometry/volume/dicom_element_lengths.cpp
        ${S}/geometry/evaluate/metrics_json.cpp
        # metrics_json's names and statistics live with the evaluator, which needs these:
        ${S}/geometry/evaluate/preparation_evaluator.cpp ${S}/geometry/evaluate/margin_outline.cpp
        ${S}/geometry/evaluate/mesh_slicer.cpp ${S}/geometry/evaluate/prepared_region.cpp
        ${S}/geometry/evaluate/shoulder_profile.cpp ${S}/geometry/evaluate/surface_distance.cpp
        ${S}/geometry/axis/long_axis.cpp ${S}/geometry/geodesic/heat_geodesics.cpp
        ${S}/geometry/registration/vertex_normals.cpp ${S}/geometry/spatial/bvh.cpp
        ${S}/geometry/spatial/kd_tree.cpp ${S}/geometry/stats/descriptive.cpp
        ${S}/geometry/laser/path_json.cpp ${S}/geometry/laser/laser_path.cpp
        ${S}/geometry/laser/laser_parameters.cpp ${S}/geometry/laser/tissue_ablation.cpp
        ${S}/geometry/prep/preparation_params.cpp
        ${S}/app/case/case_file.cpp ${S}/app/case/parameters.cpp ${S}/app/case/stage_id.cpp
        ${S}/app/case/stages/stage_common.cpp)
    foreach(f ${FUZZ_READER_SOURCES})
        if(NOT EXISTS ${f})
            list(REMOVE_ITEM FUZZ_READER_SOURCES ${f})
        endif()
    endforeach()
    find_package(Boost 1.74 REQUIRED)  # imported targets are per folder
    add_library(crownprep_fuzz_readers STATIC ${FUZZ_READER_SOURCES})
    target_include_directories(crownprep_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR})
    target_compile_definitions(crownprep_fuzz_readers PUBLIC _USE_MATH_DEFINES)
    target_link_libraries(crownprep_fuzz_readers
        PUBLIC Eigen3::Eigen OpenMeshCore OpenMeshTools Threads::Threads nlohmann_json::nlohmann_json
        PRIVATE TinyGLTF::TinyGLTF PkgConfig::STB gdcmMSFF gdcmDSED gdcmCommon ZLIB::ZLIB
        Boost::headers ${CHOLMOD_LIBRARY})
    target_include_directories(crownprep_fuzz_readers SYSTEM PUBLIC ${CHOLMOD_INCLUDE_DIR})
    include(EmbedAssets)  # sets the script path in this folder's scope
    file(GLOB_RECURSE FUZZ_ASSET_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/*.json)
    crownprep_embed_assets(crownprep_fuzz_readers FILES ${FUZZ_ASSET_FILES} BASE ${PROJECT_SOURCE_DIR}/assets)
endif()

if(NOT CROWNPREP_FUZZ_ENGINE STREQUAL "libfuzzer")
    # main() of every harness in the normal build, compiled once.
    add_library(crownprep_fuzz_replay_driver STATIC replay_driver.cpp)
    crownprep_set_warnings(crownprep_fuzz_replay_driver)
endif()

foreach(h ${FUZZ_HARNESSES})
    set(target crownprep_fuzz_${h})
    if(CROWNPREP_FUZZ_ENGINE STREQUAL "libfuzzer" AND h STREQUAL "script")
        add_executable(${target} ${h}_fuzz.cpp ${PROJECT_SOURCE_DIR}/app/gui/script.cpp
                       ${PROJECT_SOURCE_DIR}/geometry/core/result.cpp)
        target_compile_definitions(${target} PRIVATE CROWNPREP_FUZZ_SCRIPT_STANDALONE)
        target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    elseif(CROWNPREP_FUZZ_ENGINE STREQUAL "libfuzzer")
        add_executable(${target} ${h}_fuzz.cpp)
        target_link_libraries(${target} PRIVATE crownprep_fuzz_readers)
        target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    else()
        add_executable(${target} ${h}_fuzz.cpp)
        target_link_libraries(${target} PRIVATE crownprep_fuzz_replay_driver)
        if(h STREQUAL "script")
            target_link_libraries(${target} PRIVATE crownprep_gui)
        else()
            target_link_libraries(${target} PRIVATE crownprep_case)
        endif()
        crownprep_set_warnings(${target})
    endif()
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
    # The seed folders, one a line, for scripts/fuzz.sh.
    string(REPLACE ";" "\n" seeds "${FUZZ_${h}_SEEDS}")
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${h}.seeds "${seeds}\n")
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${h}.max_len "${FUZZ_${h}_MAX_LEN}\n")
    if(CROWNPREP_BUILD_TESTS AND CROWNPREP_FUZZ_ENGINE STREQUAL "replay")
        # A short, reproducible run (fixed seed; the time decides only how many inputs run).
        set(ctest_seeds ${FUZZ_${h}_SEEDS})
        if(DEFINED FUZZ_${h}_CTEST_SEEDS)
            set(ctest_seeds ${FUZZ_${h}_CTEST_SEEDS})
        endif()
        add_test(NAME fuzz_${h}
                 COMMAND ${target} --seconds ${CROWNPREP_FUZZ_SECONDS} --seed 1
                         --max-len ${FUZZ_${h}_MAX_LEN} --max-seeds 60 --timeout 30
                         ${ctest_seeds}
                 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
        set_tests_properties(fuzz_${h} PROPERTIES LABELS fuzz TIMEOUT 120)
    endif()
endforeach()
