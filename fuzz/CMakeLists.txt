# The fuzz build (-DBEAMCAST_FUZZ=ON, clang): libFuzzer targets over the
# CPU-side code that reads untrusted text, with AddressSanitizer and UBSan.
# Only the sources those readers need are compiled, so no Vulkan, glslang or
# OpenImageIO is needed. `make fuzz` builds and runs them (see the Makefile).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BEAMCAST_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()
find_package(glm REQUIRED CONFIG)
find_package(tomlplusplus REQUIRED CONFIG)

set(BC_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(beamcast_fuzz_core STATIC
  ${CMAKE_SOURCE_DIR}/engine/util/error.cpp
  ${CMAKE_SOURCE_DIR}/engine/ops/ops.cpp
  ${CMAKE_SOURCE_DIR}/engine/interval/interval.cpp
  ${CMAKE_SOURCE_DIR}/engine/expr/builder.cpp
  ${CMAKE_SOURCE_DIR}/engine/expr/params.cpp
  ${CMAKE_SOURCE_DIR}/engine/expr/parser.cpp
  ${CMAKE_SOURCE_DIR}/engine/expr/vm.cpp
  ${CMAKE_SOURCE_DIR}/engine/cpu/evaluate.cpp
  ${CMAKE_SOURCE_DIR}/engine/cpu/preview_tape.cpp
  ${CMAKE_SOURCE_DIR}/engine/cpu/preview.cpp
  ${CMAKE_SOURCE_DIR}/engine/scene/scene.cpp
  ${CMAKE_SOURCE_DIR}/engine/scene/scene_model.cpp
  ${CMAKE_SOURCE_DIR}/engine/scene/knobs.cpp
  ${CMAKE_SOURCE_DIR}/engine/scene/camera.cpp
  ${CMAKE_SOURCE_DIR}/app/args.cpp
  ${CMAKE_SOURCE_DIR}/fuzz/fuzz_targets.cpp)
target_include_directories(beamcast_fuzz_core PUBLIC ${CMAKE_SOURCE_DIR}/engine ${CMAKE_SOURCE_DIR})
target_compile_definitions(beamcast_fuzz_core PUBLIC GLM_FORCE_RADIANS)
target_compile_options(beamcast_fuzz_core PUBLIC ${BC_FUZZ_SANITIZE} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(beamcast_fuzz_core PUBLIC ${BC_FUZZ_SANITIZE})
target_link_libraries(beamcast_fuzz_core PUBLIC glm::glm tomlplusplus::tomlplusplus)
set_source_files_properties(${CMAKE_SOURCE_DIR}/engine/interval/interval.cpp ${CMAKE_SOURCE_DIR}/engine/cpu/evaluate.cpp
  ${CMAKE_SOURCE_DIR}/engine/cpu/preview_tape.cpp
  PROPERTIES COMPILE_OPTIONS "-frounding-math;-fno-fast-math")

foreach(t formula vm scene command_line)
  add_executable(fuzz_${t} ${CMAKE_SOURCE_DIR}/fuzz/fuzz_${t}.cpp)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${t} PRIVATE beamcast_fuzz_core)
endforeach()
