# The fuzz targets: a project of its own, built with Debian's clang (libFuzzer) by scripts/fuzz,
# so that the main build keeps GCC. The readers of core/ are compiled again here with coverage
# instrumentation and ASan + UBSan, as unity batches (a clean build every CI run).
cmake_minimum_required(VERSION 3.20)
project(graft_fuzz LANGUAGES C CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): CXX=clang++ cmake -S fuzz ...")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_UNITY_BUILD ON)
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()
get_filename_component(GRAFT_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMesh CONFIG REQUIRED)
find_package(NLopt REQUIRED)
find_package(TBB REQUIRED)
find_package(CGAL REQUIRED)
include(CGAL_Eigen3_support)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# Only what the harnesses reach is built. The readers (and what they call) are instrumented for
# coverage and compiled with ASan + UBSan; the rest of what load_model links against (feature
# computation, graph cuts, geodesics: never run by a harness) is compiled plain at -O0, which
# roughly halves the build.
set(GRAFT_FUZZ_SANITIZE -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                        -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)
set(FUZZ_READER_SOURCES
  core/mesh/io.cpp core/mesh/io_detail.cpp core/mesh/io_labels.cpp core/mesh/io_off_obj_stl.cpp core/mesh/io_ply.cpp core/mesh/mesh.cpp core/mesh/topology.cpp
  core/util/atomic_file.cpp core/util/progress.cpp core/util/read_file.cpp core/util/text.cpp
  core/semantic/cache.cpp core/semantic/store_format.cpp core/label/model_file.cpp core/label/model_types.cpp core/label/gentle_boost.cpp core/label/context.cpp
  core/label/assignment.cpp core/correspond/model_file.cpp core/correspond/network_shape.cpp
  core/correspond/features.cpp app/gui/settings.cpp app/gui/replay_script.cpp fuzz/harness.cpp)
set(FUZZ_LINK_ONLY_SOURCES
  core/label/features.cpp core/label/aabb_cgal.cpp core/label/face_graph.cpp core/label/graph_cut.cpp
  core/label/train.cpp core/label/apply.cpp
  core/label/joint.cpp core/geodesic/heat_solver.cpp core/geodesic/intrinsic_triangulation.cpp
  core/geodesic/mesh_topology.cpp core/mesh/adjacency.cpp core/correspond/graph.cpp)
list(TRANSFORM FUZZ_READER_SOURCES PREPEND "${GRAFT_ROOT}/")
list(TRANSFORM FUZZ_LINK_ONLY_SOURCES PREPEND "${GRAFT_ROOT}/")
set(FUZZ_DEPENDENCIES Eigen3::Eigen OpenMeshCore OpenMeshTools nlohmann_json::nlohmann_json spdlog::spdlog TBB::tbb
                      Threads::Threads NLopt::nlopt CGAL::CGAL CGAL::Eigen3_support)

add_library(fuzz_link_only STATIC ${FUZZ_LINK_ONLY_SOURCES})
target_compile_options(fuzz_link_only PRIVATE -O0)
target_include_directories(fuzz_link_only PUBLIC "${GRAFT_ROOT}")
target_compile_definitions(fuzz_link_only PUBLIC _USE_MATH_DEFINES)
target_link_libraries(fuzz_link_only PUBLIC ${FUZZ_DEPENDENCIES})

add_library(fuzz_core STATIC ${FUZZ_READER_SOURCES})
target_compile_options(fuzz_core PRIVATE ${GRAFT_FUZZ_SANITIZE})
target_link_libraries(fuzz_core PUBLIC fuzz_link_only)

# One executable per harness of fuzz/harness.cpp.
set(GRAFT_FUZZ_TARGETS off obj ply stl psb_labels seg_labels selection cache_entry store_segment model correspond_model
                       settings replay_script)
foreach(target ${GRAFT_FUZZ_TARGETS})
  add_executable(fuzz_${target} fuzzer.cpp)
  set_target_properties(fuzz_${target} PROPERTIES UNITY_BUILD OFF)
  target_compile_options(fuzz_${target} PRIVATE ${GRAFT_FUZZ_SANITIZE})
  target_compile_definitions(fuzz_${target} PRIVATE GRAFT_FUZZ_TARGET="${target}")
  target_link_libraries(fuzz_${target} PRIVATE fuzz_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
