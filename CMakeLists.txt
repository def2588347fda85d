cmake_minimum_required(VERSION 3.20)
project(graft VERSION 0.1.0 LANGUAGES C CXX)

# Options, each with its default.
option(GRAFT_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(GRAFT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(GRAFT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRAFT_BUILD_BENCH "Build the benchmark suite into graft (graft bench)" ON)
option(GRAFT_UNITY "Compile each target as a few unity batches (a faster clean build, a slower one-file rebuild)" OFF)
set(GRAFT_UNITY_BATCH_SIZE 8 CACHE STRING "Source files per unity batch when GRAFT_UNITY is on")
set(GRAFT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "The shared folder beside the project (PSB data, design); tests skip when it is absent")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Unity batches share the parsing and the template instantiations of the headers their files
# include (the precompiled header only saves the parsing). Files of one target may then meet in one
# batch, so helpers in anonymous namespaces must have distinct names within their namespace.
if(GRAFT_UNITY)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE ${GRAFT_UNITY_BATCH_SIZE})
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# ---------------------------------------------------------------- dependencies
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMesh CONFIG REQUIRED)
find_package(NLopt REQUIRED)
find_package(TBB REQUIRED)
find_package(CGAL REQUIRED)
# Sparse symmetric eigensolver (shift-invert Lanczos) for the spectral signatures (core/semantic).
find_package(Spectra 1.0 CONFIG REQUIRED)
include(CGAL_Eigen3_support)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(glm REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

add_library(graft_warnings INTERFACE)
target_compile_options(graft_warnings INTERFACE -Wall -Wextra -Wpedantic
  # GCC 12 reports OpenMesh's property push_back (inlined into std::vector) as maybe-uninitialized:
  # a false positive inside system headers that the SYSTEM include cannot silence.
  -Wno-maybe-uninitialized)
if(GRAFT_WERROR)
  target_compile_options(graft_warnings INTERFACE -Werror)
endif()
if(GRAFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------- precompiled headers
# The heavy third-party headers most files include: parsing them once per target instead of once
# per file roughly halves a clean build on 2 cores (CLI11 alone costs 6 s a file).
set(GRAFT_PCH_COMMON
  <algorithm> <cmath> <filesystem> <functional> <map> <memory> <string> <vector>
  <Eigen/Core> <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh> <nlohmann/json.hpp>
  <spdlog/spdlog.h> <tbb/parallel_for.h>)

# ---------------------------------------------------------------- graft_core
# Every room of core/ is globbed so that a new file needs no edit here.
file(GLOB_RECURSE GRAFT_CORE_SOURCES CONFIGURE_DEPENDS core/*.cpp)
# core/correspond/ is a library of its own (graft_correspond, below): it links libtorch, which the
# rest of the core never needs.
list(FILTER GRAFT_CORE_SOURCES EXCLUDE REGEX "/core/correspond/")
# The CGAL translation units (*_cgal.cpp) cost the most by far; listed together, they share one
# unity batch, so its CGAL headers are parsed and their common instantiations compiled once.
set(GRAFT_CORE_CGAL_SOURCES ${GRAFT_CORE_SOURCES})
list(FILTER GRAFT_CORE_CGAL_SOURCES INCLUDE REGEX "_cgal\\.cpp$")
list(FILTER GRAFT_CORE_SOURCES EXCLUDE REGEX "_cgal\\.cpp$")
list(PREPEND GRAFT_CORE_SOURCES ${GRAFT_CORE_CGAL_SOURCES})
add_library(graft_core STATIC ${GRAFT_CORE_SOURCES})
target_include_directories(graft_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(graft_core
  PUBLIC Eigen3::Eigen OpenMeshCore OpenMeshTools nlohmann_json::nlohmann_json spdlog::spdlog
         TBB::tbb Threads::Threads
  PRIVATE graft_warnings NLopt::nlopt CGAL::CGAL CGAL::Eigen3_support Spectra::Spectra)
# OpenMesh headers define M_PI on their own; keep its math constants available.
target_compile_definitions(graft_core PUBLIC _USE_MATH_DEFINES)
target_precompile_headers(graft_core PRIVATE ${GRAFT_PCH_COMMON})

# ---------------------------------------------------------------- graft_correspond, graft_torch
# Dense correspondence (TC-NET, core/correspond/). Only the *_torch.cpp files include libtorch
# (about 20 s a file to compile); they form the module libgraft_torch.so, which network.cpp loads
# when the first network is made, so that no executable links libtorch's ~290 libraries and pays
# for them at every start (network_backend.hpp). The others see the network through network.hpp.
find_package(Torch REQUIRED)
add_library(graft_torch MODULE core/correspond/network_torch.cpp core/correspond/network_shape.cpp)
set_target_properties(graft_torch PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}" UNITY_BUILD OFF)
target_include_directories(graft_torch PRIVATE ${CMAKE_SOURCE_DIR})
# Torch's headers are not warning-clean under -Wpedantic: include them as system headers.
target_include_directories(graft_torch SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_link_libraries(graft_torch PRIVATE graft_warnings Eigen3::Eigen "${TORCH_LIBRARIES}")

file(GLOB GRAFT_CORRESPOND_SOURCES CONFIGURE_DEPENDS core/correspond/*.cpp)
list(FILTER GRAFT_CORRESPOND_SOURCES EXCLUDE REGEX "_torch\\.cpp$")
add_library(graft_correspond STATIC ${GRAFT_CORRESPOND_SOURCES})
target_include_directories(graft_correspond PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(graft_correspond PUBLIC graft_core ${CMAKE_DL_LIBS} PRIVATE graft_warnings)
target_compile_definitions(graft_correspond PRIVATE GRAFT_TORCH_MODULE_DIR="${CMAKE_BINARY_DIR}")
target_precompile_headers(graft_correspond PRIVATE ${GRAFT_PCH_COMMON})
# Whatever links the network gets the module built beside it.
add_dependencies(graft_correspond graft_torch)

# ---------------------------------------------------------------- glad (OpenGL 3.3 core loader)
# Generated at build time by Debian's python3-glad; --reproducible keeps it offline.
find_program(GLAD_PROGRAM glad REQUIRED)
set(GLAD_DIR "${CMAKE_BINARY_DIR}/glad")
add_custom_command(
  OUTPUT "${GLAD_DIR}/src/gl.c" "${GLAD_DIR}/include/glad/gl.h"
  COMMAND "${GLAD_PROGRAM}" --api gl:core=3.3 --out-path "${GLAD_DIR}" --reproducible --quiet c
  COMMENT "Generating the glad OpenGL 3.3 core loader")
add_library(graft_glad STATIC "${GLAD_DIR}/src/gl.c")
target_include_directories(graft_glad SYSTEM PUBLIC "${GLAD_DIR}/include")

# ---------------------------------------------------------------- graft_render
file(GLOB_RECURSE GRAFT_SHADERS CONFIGURE_DEPENDS shaders/*.glsl)
set(GRAFT_SHADER_HEADER "${CMAKE_BINARY_DIR}/generated/graft_shaders.hpp")
add_custom_command(
  OUTPUT "${GRAFT_SHADER_HEADER}"
  COMMAND ${CMAKE_COMMAND} -DOUT=${GRAFT_SHADER_HEADER} -DSHADER_DIR=${CMAKE_SOURCE_DIR}/shaders
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${GRAFT_SHADERS} ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders")
file(GLOB_RECURSE GRAFT_RENDER_SOURCES CONFIGURE_DEPENDS render/*.cpp)
add_library(graft_render STATIC ${GRAFT_RENDER_SOURCES} "${GRAFT_SHADER_HEADER}")
target_include_directories(graft_render PUBLIC ${CMAKE_SOURCE_DIR} PRIVATE "${CMAKE_BINARY_DIR}/generated")
target_link_libraries(graft_render PUBLIC graft_glad glm::glm Eigen3::Eigen PkgConfig::OSMESA PkgConfig::STB
                                   PRIVATE graft_warnings)

# ---------------------------------------------------------------- Dear ImGui OpenGL3 backend
# Debian's libimgui.a carries an OpenGL3 backend that loads GL through GLX and fails under
# OSMesa; compile the installed backend source against glad instead (see PLATFORM.md).
set(IMGUI_GL3_BACKEND /usr/share/doc/libimgui-dev/examples/backends/imgui_impl_opengl3.cpp)
if(NOT EXISTS ${IMGUI_GL3_BACKEND})
  message(FATAL_ERROR "${IMGUI_GL3_BACKEND} is missing: install Debian's libimgui-dev")
endif()
add_library(graft_imgui_gl3 STATIC ${IMGUI_GL3_BACKEND})
target_compile_definitions(graft_imgui_gl3 PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
target_compile_options(graft_imgui_gl3 PRIVATE -include glad/gl.h -w)
target_include_directories(graft_imgui_gl3 PRIVATE /usr/include/imgui/backends)
target_link_libraries(graft_imgui_gl3 PUBLIC graft_glad PkgConfig::IMGUI)

# ---------------------------------------------------------------- the graft executable
file(GLOB_RECURSE GRAFT_APP_SOURCES CONFIGURE_DEPENDS app/*.cpp)
if(GRAFT_BUILD_BENCH)
  file(GLOB_RECURSE GRAFT_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  list(APPEND GRAFT_APP_SOURCES ${GRAFT_BENCH_SOURCES})
endif()
add_executable(graft ${GRAFT_APP_SOURCES})
target_include_directories(graft PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(graft PRIVATE
  GRAFT_VERSION="${PROJECT_VERSION}"
  GRAFT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GRAFT_SHARED_DIR="${GRAFT_SHARED_DIR}")
# The ImGui backend objects go first so that they win over the copies inside libimgui.a.
target_link_libraries(graft PRIVATE graft_imgui_gl3 graft_correspond graft_core graft_render glfw PkgConfig::IMGUI
                                    NLopt::nlopt CLI11::CLI11 graft_warnings)
target_precompile_headers(graft PRIVATE ${GRAFT_PCH_COMMON} <CLI/CLI.hpp>)

# ---------------------------------------------------------------- the default database
# Generated by the freshly built executable so the data always matches the generator.
set(GRAFT_DEFAULT_DB "${CMAKE_BINARY_DIR}/assets/default_db")
if(EXISTS "${CMAKE_SOURCE_DIR}/app/cli/generate.cpp")
add_custom_command(
  OUTPUT "${GRAFT_DEFAULT_DB}/.complete"
  COMMAND $<TARGET_FILE:graft> generate --out "${GRAFT_DEFAULT_DB}" --seed 1
  COMMAND ${CMAKE_COMMAND} -E touch "${GRAFT_DEFAULT_DB}/.complete"
  DEPENDS graft
  COMMENT "Generating the default database")
add_custom_target(default_db ALL DEPENDS "${GRAFT_DEFAULT_DB}/.complete")
set(GRAFT_DEFAULT_DB_STAMP "${GRAFT_DEFAULT_DB}/.complete")
else()
  add_custom_target(default_db)
endif()
target_compile_definitions(graft PRIVATE GRAFT_DEFAULT_DB="${GRAFT_DEFAULT_DB}")

# ---------------------------------------------------------------- tests
if(GRAFT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB_RECURSE GRAFT_TEST_SOURCES CONFIGURE_DEPENDS tests/*_test.cpp tests/support/*.cpp)
  # The GUI's session, settings and replay-script checks (no UI, no OpenGL) and the fuzz harnesses
  # (fuzz/harness.cpp, replayed over their corpus) are tested directly.
  add_executable(graft_tests ${GRAFT_TEST_SOURCES} app/gui/session.cpp app/gui/background_index.cpp app/gui/session_structure.cpp app/gui/settings.cpp
                             app/gui/replay_script.cpp
                             fuzz/harness.cpp)
  target_include_directories(graft_tests PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(graft_tests PRIVATE graft_correspond graft_core graft_render GTest::gtest_main GTest::gmock graft_warnings)
  target_compile_definitions(graft_tests PRIVATE
    GRAFT_EXE="$<TARGET_FILE:graft>"
    GRAFT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    GRAFT_SHARED_DIR="${GRAFT_SHARED_DIR}"
    GRAFT_DEFAULT_DB="${GRAFT_DEFAULT_DB}")
  target_precompile_headers(graft_tests PRIVATE ${GRAFT_PCH_COMMON} <gtest/gtest.h>)
  # The tests run the graft executable and read the default database, but their objects need
  # neither: a link-time dependency (not add_dependencies, which would hold back every compile of
  # graft_tests until graft is linked and the database generated) lets both build side by side.
  set_property(TARGET graft_tests APPEND PROPERTY LINK_DEPENDS
    "$<TARGET_FILE:graft>" ${GRAFT_DEFAULT_DB_STAMP})
  gtest_discover_tests(graft_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  # Mutated files of every kind through the executable, checked against CLI.md's error contract
  # (scripts/hostile; a fixed seed and a small share of the full run, which docs/INPUT.md reports).
  add_test(NAME HostileInput.MutatedFilesThroughTheExecutable
           COMMAND python3 ${CMAKE_SOURCE_DIR}/scripts/hostile --graft $<TARGET_FILE:graft> --scale 0.03 --seed 7
                   --jobs 1 --out ${CMAKE_BINARY_DIR}/hostile_test)
  set_tests_properties(HostileInput.MutatedFilesThroughTheExecutable PROPERTIES TIMEOUT 900)
endif()
