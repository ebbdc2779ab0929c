cmake_minimum_required(VERSION 3.25)
project(whitted LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(WHITTED_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(WHITTED_FUZZ "Build libFuzzer targets (needs clang)" OFF)

find_package(Vulkan REQUIRED)
find_package(glfw3 REQUIRED)
find_package(GTest REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenEXR 3 CONFIG REQUIRED)  # Debian: libopenexr-dev (OpenEXR 3.1)
find_package(Threads REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_program(SPIRV_VAL spirv-val REQUIRED)
find_package(embree 3 QUIET)
# stb (header-only): Debian's libstb-dev puts it in /usr/include/stb; elsewhere on the include path.
find_path(STB_INCLUDE_DIR stb_image.h HINTS /usr/include/stb PATH_SUFFIXES stb REQUIRED)
# CLI11 (header-only), the command line's parser: Debian's libcli11-dev.
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp)
if(NOT CLI11_INCLUDE_DIR)
  message(FATAL_ERROR "CLI11 not found (CLI/CLI.hpp): install libcli11-dev (tools/install-deps.sh), "
                      "or pass -DCLI11_INCLUDE_DIR=DIR, the directory that holds CLI/CLI.hpp")
endif()

# One interface target carries the warning set (errors on our code) and sanitizer flags.
add_library(whitted_flags INTERFACE)
target_compile_options(whitted_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual -Wcast-align
  -Wformat=2 -Wimplicit-fallthrough -Wmissing-declarations -Wundef -Werror
  # Vulkan structs are initialised as {sType}, which zeroes the rest by the language rules.
  -Wno-missing-field-initializers)
if(WHITTED_SANITIZE)
  target_compile_options(whitted_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(whitted_flags INTERFACE -fsanitize=address,undefined)
endif()

# ---- Shaders: every .comp under shaders/ and tests/shader/ becomes SPIR-V embedded in the
# binary. glslang writes a depfile, so editing an included GLSL file rebuilds exactly the
# modules that include it; warnings fail the build and spirv-val checks every module.
file(GLOB WHITTED_SHADERS CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/shaders/*.comp ${CMAKE_SOURCE_DIR}/tests/shader/*.comp)
set(SPIRV_DIR ${CMAKE_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${SPIRV_DIR})
set(SPIRV_HEADERS "")
set(SPIRV_INCLUDES "")
set(SPIRV_ENTRIES "")
foreach(src ${WHITTED_SHADERS})
  get_filename_component(name ${src} NAME_WE)
  set(hdr ${SPIRV_DIR}/${name}.h)
  add_custom_command(
    OUTPUT ${hdr}
    COMMAND ${CMAKE_SOURCE_DIR}/tools/compile-shader.sh ${GLSLANG_VALIDATOR} ${SPIRV_VAL}
            ${src} ${hdr} ${SPIRV_DIR}/${name}.d kSpirv_${name}
            ${CMAKE_SOURCE_DIR}/shaders ${CMAKE_SOURCE_DIR}/tests/shader
    DEPENDS ${src} ${CMAKE_SOURCE_DIR}/tools/compile-shader.sh
    DEPFILE ${SPIRV_DIR}/${name}.d
    COMMENT "glslang ${name}.comp"
    VERBATIM)
  list(APPEND SPIRV_HEADERS ${hdr})
  string(APPEND SPIRV_INCLUDES "#include \"${name}.h\"\n")
  string(APPEND SPIRV_ENTRIES "    {\"${name}\", {kSpirv_${name}, sizeof(kSpirv_${name}) / 4}},\n")
endforeach()
configure_file(${CMAKE_SOURCE_DIR}/src/vk/spirv_registry.cpp.in ${SPIRV_DIR}/spirv_registry.cpp @ONLY)

# ---- Third-party implementations (tinygltf, stb), compiled once without our warning set.
add_library(whitted_thirdparty STATIC src/thirdparty/stb_impl.cpp src/thirdparty/tinygltf_impl.cpp)
target_include_directories(whitted_thirdparty PUBLIC ${STB_INCLUDE_DIR})
target_compile_options(whitted_thirdparty PRIVATE -w)
target_link_libraries(whitted_thirdparty PUBLIC nlohmann_json::nlohmann_json)
if(WHITTED_SANITIZE)
  target_compile_options(whitted_thirdparty PRIVATE -fsanitize=address,undefined)
endif()

# ---- Libraries, one per room of src/ (DESIGN.md), so each can be built and tested alone.
macro(whitted_room name)
  file(GLOB ${name}_SOURCES CONFIGURE_DEPENDS ${ARGN})
  if(${name}_SOURCES)
    add_library(${name} STATIC ${${name}_SOURCES})
    set(scope PUBLIC)
  else()  # a room that is headers only (so far)
    add_library(${name} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${name} ${scope} ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/shaders)
  target_compile_definitions(${name} ${scope} GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
  target_link_libraries(${name} ${scope} whitted_flags)
endmacro()

whitted_room(whitted_vk ${CMAKE_SOURCE_DIR}/src/util/*.cpp ${CMAKE_SOURCE_DIR}/src/vk/*.cpp)
target_sources(whitted_vk PRIVATE ${SPIRV_DIR}/spirv_registry.cpp ${SPIRV_HEADERS})
target_include_directories(whitted_vk PRIVATE ${SPIRV_DIR})
target_link_libraries(whitted_vk ${scope} Vulkan::Vulkan Threads::Threads)

# CPU references of the shader library (the harness compares against them; the BVH uses them).
whitted_room(whitted_ref ${CMAKE_SOURCE_DIR}/src/ref/*.cpp)

whitted_room(whitted_scene ${CMAKE_SOURCE_DIR}/src/scene/*.cpp)
target_link_libraries(whitted_scene ${scope} whitted_thirdparty nlohmann_json::nlohmann_json)

whitted_room(whitted_bvh ${CMAKE_SOURCE_DIR}/src/bvh/*.cpp)
target_link_libraries(whitted_bvh ${scope} whitted_ref whitted_scene Threads::Threads)

whitted_room(whitted_render ${CMAKE_SOURCE_DIR}/src/render/*.cpp)
target_link_libraries(whitted_render ${scope} whitted_vk whitted_bvh whitted_scene whitted_ref)
target_link_libraries(whitted_render PRIVATE OpenEXR::OpenEXR)  # writeExr (render/image.cpp)

# The bench's ray lists and device runs (src/bench/; the Embree glue beside them is added to
# whitted below when Embree is found).
whitted_room(whitted_bench ${CMAKE_SOURCE_DIR}/src/bench/rays.cpp)
target_link_libraries(whitted_bench ${scope} whitted_render)

# The trade-off study's reference cache, BVH sweep and what its sweeps share (src/tradeoff/).
whitted_room(whitted_tradeoff ${CMAKE_SOURCE_DIR}/src/tradeoff/*.cpp)
target_link_libraries(whitted_tradeoff ${scope} whitted_render nlohmann_json::nlohmann_json)

# The cost model, the quality ladder and the choice for a time budget (src/budget/, issue 29).
whitted_room(whitted_budget ${CMAKE_SOURCE_DIR}/src/budget/*.cpp)
target_link_libraries(whitted_budget ${scope} whitted_render nlohmann_json::nlohmann_json)

# The viewer: window (the only room that includes GLFW), frame loop, camera rig, present pass,
# frameless scheduling, the frameless study.
whitted_room(whitted_viewer ${CMAKE_SOURCE_DIR}/src/viewer/*.cpp)
target_link_libraries(whitted_viewer ${scope} whitted_render glfw)

file(GLOB WHITTED_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
add_executable(whitted ${WHITTED_APP_SOURCES})
target_include_directories(whitted SYSTEM PRIVATE ${CLI11_INCLUDE_DIR})
target_link_libraries(whitted PRIVATE whitted_render whitted_viewer whitted_bench whitted_tradeoff whitted_budget)

# ---- Tests: CPU tests and device tests (shader harness, render tests), all through ctest.
enable_testing()
# ctest runs each gtest suite in one process (tools/gtest_suites.py lists the cases after the
# build and writes one add_test per suite, named SUITE.*): a device test's process costs 0.7 s on
# lavapipe, 1.2 s under ASan, before its first case runs. A failing entry's output names the case.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
function(whitted_suite_tests target label)
  cmake_parse_arguments(arg "" "FILTER;SUFFIX" "" ${ARGN})
  set(out "${CMAKE_CURRENT_BINARY_DIR}/${target}_${label}_suites.cmake")
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/gtest_suites.py $<TARGET_FILE:${target}> ${label}
            ${out} "${arg_FILTER}" "${arg_SUFFIX}"
    VERBATIM)
  set(wrapper "${CMAKE_CURRENT_BINARY_DIR}/${target}_${label}_include.cmake")
  file(WRITE ${wrapper} "if(EXISTS \"${out}\")\n  include(\"${out}\")\nelse()\n"
       "  add_test(${target}_${label}_NOT_BUILT ${target}_${label}_NOT_BUILT)\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${wrapper})
endfunction()
file(GLOB WHITTED_CPU_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cpu/*.cpp)
add_executable(test_cpu ${WHITTED_CPU_TESTS} ${CMAKE_SOURCE_DIR}/src/viewer/frameless.cpp)
target_link_libraries(test_cpu PRIVATE whitted_render whitted_budget GTest::gtest_main OpenEXR::OpenEXR)
target_compile_definitions(test_cpu PRIVATE WHITTED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# BvhSlow.* (the 5M-triangle build) is not listed: it is one entry labelled `slow`, below.
whitted_suite_tests(test_cpu cpu FILTER "-BvhSlow.*")
add_test(NAME BvhSlow.FiveMillionTrianglesBuild COMMAND test_cpu --gtest_filter=BvhSlow.FiveMillionTrianglesBuild)
# It must have run and passed (a filter that matches nothing would pass with no test).
set_tests_properties(BvhSlow.FiveMillionTrianglesBuild PROPERTIES LABELS "cpu;slow" TIMEOUT 600
                     PASS_REGULAR_EXPRESSION "\\[  PASSED  \\] 1 test\\.")

# The shader unit-test harness: GLSL functions on the device against their CPU references; each
# driver tests/shader/test_NAME.cpp runs the kernels tests/shader/test_*.comp beside it.
file(GLOB WHITTED_SHADER_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/shader/*.cpp)
add_executable(test_shaders ${WHITTED_SHADER_TESTS} ${CMAKE_SOURCE_DIR}/tests/gpu/harness.cpp)
target_include_directories(test_shaders PRIVATE ${CMAKE_SOURCE_DIR}/tests/gpu)
target_link_libraries(test_shaders PRIVATE whitted_vk whitted_ref whitted_bvh GTest::gtest)
target_compile_definitions(test_shaders PRIVATE WHITTED_SHADER_TESTS_HAVE_BVH)
whitted_suite_tests(test_shaders shaders)

# Device tests of the renderer: layout, traversal against the CPU, analytic pixels, goldens.
file(GLOB WHITTED_GPU_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/gpu/*.cpp)
if(WHITTED_GPU_TESTS)
add_executable(test_gpu ${WHITTED_GPU_TESTS})
target_link_libraries(test_gpu PRIVATE whitted_render GTest::gtest)
target_compile_definitions(test_gpu PRIVATE WHITTED_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           WHITTED_BINARY="$<TARGET_FILE:whitted>")
add_dependencies(test_gpu whitted)
# Repeats of a kind of render test, labelled `repeat` (not also `gpu`: CMake 3.25's discovery
# splits a list-valued LABELS into separate properties): the cases of the parametrised
# suites but one (by index: RenderDepthAov keeps 5, teapot_s2.nff; RenderWavefrontScenes keeps 7,
# BoxTextured.glb) and the Robust* cases whose suite keeps smaller cases of the same renders. The
# Release pass runs them; the sanitizer pass leaves them out (-LE 'slow|repeat'): the host code
# they exercise is that of the cases it keeps (docs/hardening.md).
set(WHITTED_GPU_REPEATS
  RobustGeometry.ClosedMeshesSeenFromInsideAreWatertight RobustGeometry.CoincidentSurfacesShowOneOfThem
  RobustGeometry.LongThinTrianglesLeaveNoCracks RobustMedia.BeerLawOverKappaTimesDistanceZeroToTenThousand
  RobustMedia.IorOneDielectricIsInvisible RobustScale.DefaultSceneIsScaleInvariant)
foreach(i 0 1 2 3 4 6 7)
  list(APPEND WHITTED_GPU_REPEATS Scenes/RenderDepthAov.MatchesTheCpuTraversal/${i})
endforeach()
foreach(i 0 1 2 3 4 5 6)
  list(APPEND WHITTED_GPU_REPEATS Scenes/RenderWavefrontScenes.MatchesTheMegakernel/${i})
endforeach()
string(JOIN ":" WHITTED_GPU_REPEATS_FILTER ${WHITTED_GPU_REPEATS})
whitted_suite_tests(test_gpu gpu FILTER "-${WHITTED_GPU_REPEATS_FILTER}")
whitted_suite_tests(test_gpu repeat FILTER "${WHITTED_GPU_REPEATS_FILTER}" SUFFIX ".repeat")
endif()

# The tests' own translation units hold test logic, not the work (the libraries they call keep
# the build type's optimisation), so they are compiled at a lower level: -O1 in optimised builds
# (13 -> 8 s for test_robust_scale.cpp), -O0 in the sanitizer build, which also compiles
# tinygltf's implementation (a parser run on small files) and the CLI11 unit that way (tinygltf
# 48 -> 17 s): the builds are the longest steps of tools/test.sh after the sanitizer's tests.
# ASan and UBSan check -O0 code as they check -O1 code.
if(WHITTED_SANITIZE)
  set_source_files_properties(${WHITTED_CPU_TESTS} ${WHITTED_SHADER_TESTS} ${WHITTED_GPU_TESTS}
                              ${CMAKE_SOURCE_DIR}/src/thirdparty/tinygltf_impl.cpp
                              ${CMAKE_SOURCE_DIR}/src/app/cli.cpp PROPERTIES COMPILE_OPTIONS -O0)
elseif(CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  set_source_files_properties(${WHITTED_CPU_TESTS} ${WHITTED_SHADER_TESTS} ${WHITTED_GPU_TESTS}
                              PROPERTIES COMPILE_OPTIONS -O1)
endif()

file(GLOB WHITTED_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cli/*.sh)
foreach(t ${WHITTED_CLI_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${t} $<TARGET_FILE:whitted> ${CMAKE_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli)
endforeach()

# ---- Benchmark: optional Embree (`whitted bench` compares against it when found; the rest of
# the project builds without it). src/bench/embree_bench.cpp is the Embree glue; the command
# (src/app/bench.cpp) and the whitted_bench room are built either way.
if(embree_FOUND)
  target_sources(whitted PRIVATE ${CMAKE_SOURCE_DIR}/src/bench/embree_bench.cpp)
  target_link_libraries(whitted PRIVATE embree)
  target_compile_definitions(whitted PRIVATE WHITTED_HAVE_EMBREE=1)
endif()
# ---- End of benchmark block.

# ---- Hardening (issue 9): fuzz targets, and the labels of the fault tests. tools/ci-fuzz.sh
# builds the fuzzers (-DWHITTED_FUZZ=ON, clang); tools/ci-sanitize.sh leaves out the tests
# labelled `slow` under ASan (docs/hardening.md).
if(WHITTED_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/cli/fault_big_scene.sh)
  set_tests_properties(cli.fault_big_scene PROPERTIES LABELS "cli;slow" TIMEOUT 600)
endif()
# The Slurm tests (a cluster each, 25-70 s) and the animation's render comparisons (24 renders)
# run in the Release pass; the sanitizer pass covers the same host code through the CPU tests
# (loaders, samplers) and the other render tests.
foreach(t local_slurm farm animation_pose)
  if(EXISTS ${CMAKE_SOURCE_DIR}/tests/cli/${t}.sh)
    set_tests_properties(cli.${t} PROPERTIES LABELS "cli;slow" TIMEOUT 900)
  endif()
endforeach()
# ---- End of hardening block.
