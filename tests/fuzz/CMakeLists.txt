# libFuzzer targets of every parser, built with -DWHITTED_FUZZ=ON and clang (tools/ci-fuzz.sh):
#   fuzz_json, fuzz_nff, fuzz_ply,
#   fuzz_gltf                        the scene loaders on arbitrary bytes
#   fuzz_cli                         the command line (parseCommandLine, applyKnob)
# Everything in this build directory is compiled with -fsanitize=fuzzer-no-link plus ASan and
# UBSan, so that coverage reaches into the loaders and the third-party parsers they call.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WHITTED_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++ ...)")
endif()

set(WHITTED_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
target_compile_options(whitted_flags INTERFACE ${WHITTED_FUZZ_FLAGS})
target_link_options(whitted_flags INTERFACE -fsanitize=address,undefined)
target_compile_options(whitted_thirdparty PRIVATE ${WHITTED_FUZZ_FLAGS})

add_custom_target(fuzz)
foreach(name json nff ply gltf cli)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz fuzz_${name})
endforeach()
foreach(name json nff ply gltf)
  target_link_libraries(fuzz_${name} PRIVATE whitted_scene)
endforeach()
# The glTF fuzzer also builds the two-level BVH of the instances it loads.
target_link_libraries(fuzz_gltf PRIVATE whitted_bvh)
# The command line's CLI11 glue lives in src/app/cli.cpp, the knob table in render/settings.cpp
# and the value parsers in util/parse.cpp: those three are compiled in, not whitted_render (the
# commands, the renderer and its shaders are not what this fuzzer reaches; `ninja fuzz` then
# builds only the loaders besides the fuzzers).
target_sources(fuzz_cli PRIVATE ${CMAKE_SOURCE_DIR}/src/app/cli.cpp ${CMAKE_SOURCE_DIR}/src/render/settings.cpp
                                ${CMAKE_SOURCE_DIR}/src/util/parse.cpp)
target_include_directories(fuzz_cli SYSTEM PRIVATE ${CLI11_INCLUDE_DIR})
target_link_libraries(fuzz_cli PRIVATE whitted_scene Vulkan::Vulkan)
