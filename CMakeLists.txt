# beamcast — beam casting implicit surfaces with interval arithmetic on Vulkan.
# Layout: engine/ (library), shaders/ (GLSL fragments, embedded at build time and
# compiled at run time by glslang), app/ (the `beamcast` command line),
# viewer/ (GLFW front end), tests/ (one GoogleTest binary, run by CTest).
cmake_minimum_required(VERSION 3.20)
project(beamcast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# Warnings on; a switch over the op enum that misses a case is an error, so
# adding a row to the ops table (engine/ops/ops.h) without handling it everywhere
# fails the build.
# -Wno-missing-field-initializers: Vulkan structs are written `VkFooInfo ci{VK_STRUCTURE_TYPE_FOO}`,
# which zero-initialises the other members on purpose.
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Werror=switch -Werror=return-type
                    -Wno-missing-field-initializers)

# The fuzz build: its own build folder, clang, only the fuzz targets.
option(BEAMCAST_FUZZ "Build only the libFuzzer targets of fuzz/ (clang)" OFF)
if(BEAMCAST_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

# The sanitizer build (its own build folder): AddressSanitizer and UBSan on
# everything, and undefined behaviour stops the program rather than
# printing and going on, so a test fails on it.
option(BEAMCAST_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(BEAMCAST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# Debian's glslang is built without RTTI, so UBSan's check of dynamic types
# (vptr) cannot link against its classes: off where they are used.
macro(bc_no_vptr_check)
  if(BEAMCAST_SANITIZE)
    set_property(SOURCE ${ARGN} APPEND PROPERTY COMPILE_OPTIONS -fno-sanitize=vptr)
  endif()
endmacro()

find_package(Vulkan REQUIRED)
find_package(glslang REQUIRED CONFIG)
find_package(glm REQUIRED CONFIG)
# Debian 12's OpenImageIOConfig.cmake lists /usr/include/opencv4 as an include
# directory, which only exists with libopencv-dev installed; find the library
# directly instead of pulling in OpenCV's headers.
find_path(OIIO_INCLUDE_DIR OpenImageIO/imageio.h REQUIRED)
find_library(OIIO_LIBRARY OpenImageIO REQUIRED)
find_library(OIIO_UTIL_LIBRARY OpenImageIO_Util REQUIRED)
add_library(bc_oiio INTERFACE)
target_include_directories(bc_oiio INTERFACE ${OIIO_INCLUDE_DIR})
target_link_libraries(bc_oiio INTERFACE ${OIIO_LIBRARY} ${OIIO_UTIL_LIBRARY})
find_package(tomlplusplus REQUIRED CONFIG)
find_package(Threads REQUIRED)

# --- shaders: every file under shaders/ is embedded as a string table --------
file(GLOB_RECURSE BC_SHADER_FILES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/shaders/*.glsl ${CMAKE_SOURCE_DIR}/shaders/*.comp
     ${CMAKE_SOURCE_DIR}/shaders/*.h)
set(BC_EMBED_CPP ${CMAKE_BINARY_DIR}/generated/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${BC_EMBED_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${BC_EMBED_CPP} -DROOT=${CMAKE_SOURCE_DIR}/shaders
          "-DFILES=${BC_SHADER_FILES}" -P ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${BC_SHADER_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding shader sources" VERBATIM)

# --- the engine library -------------------------------------------------------
file(GLOB_RECURSE BC_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/engine/*.cpp)
list(FILTER BC_ENGINE_SOURCES EXCLUDE REGEX "/engine/image/image_oiio\\.cpp$")
add_library(beamcast_engine STATIC ${BC_ENGINE_SOURCES} ${BC_EMBED_CPP})
target_include_directories(beamcast_engine PUBLIC ${CMAKE_SOURCE_DIR}/engine ${CMAKE_SOURCE_DIR})
target_link_libraries(beamcast_engine PUBLIC
  Vulkan::Vulkan glm::glm tomlplusplus::tomlplusplus
  glslang::glslang glslang::SPIRV glslang::glslang-default-resource-limits Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(beamcast_engine PUBLIC GLM_FORCE_RADIANS)
# The CPU reference switches the rounding mode (fesetround): the compiler must
# not constant-fold or reorder floating point across those switches.
set_source_files_properties(${CMAKE_SOURCE_DIR}/engine/interval/interval.cpp ${CMAKE_SOURCE_DIR}/engine/cpu/evaluate.cpp
  ${CMAKE_SOURCE_DIR}/engine/cpu/preview_tape.cpp
  PROPERTIES COMPILE_OPTIONS "-frounding-math;-fno-fast-math")

bc_no_vptr_check(${CMAKE_SOURCE_DIR}/engine/codegen/compiler.cpp)

# Image I/O through OpenImageIO, a module the engine loads (dlopen) on the
# first image read or write: Debian's OpenImageIO maps about 260 libraries
# (OpenCV, FFmpeg, GDAL, ...), whose loading would otherwise be paid by every
# process before main. Found beside the executable, else in this build folder.
add_library(beamcast_image_oiio MODULE ${CMAKE_SOURCE_DIR}/engine/image/image_oiio.cpp)
set_target_properties(beamcast_image_oiio PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(beamcast_image_oiio PRIVATE ${CMAKE_SOURCE_DIR}/engine)
target_link_libraries(beamcast_image_oiio PRIVATE bc_oiio)
set_property(SOURCE ${CMAKE_SOURCE_DIR}/engine/image/image_io.cpp APPEND PROPERTY
             COMPILE_DEFINITIONS BC_IMAGE_MODULE_DIR="${CMAKE_BINARY_DIR}")

# --- the command line -----------------------------------------------------------
file(GLOB BC_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/*.cpp)
add_executable(beamcast ${BC_APP_SOURCES})
target_link_libraries(beamcast PRIVATE beamcast_engine)
add_dependencies(beamcast beamcast_image_oiio)

# --- the viewer ------------------------------------------------------------------
# beamcast-view: GLFW window, Vulkan swapchain, Dear ImGui panel. Debian's
# libimgui-dev ships one static library holding ImGui and all its backends
# (the GLFW and Vulkan ones included), found through pkg-config; it needs stb.
# beamcast_viewer_core is the part without a window (tested headless).
option(BEAMCAST_VIEWER "Build the GLFW viewer (beamcast-view)" ON)
if(BEAMCAST_VIEWER)
  find_package(glfw3 REQUIRED CONFIG)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  add_library(beamcast_viewer_core STATIC
    viewer/surface_editor.cpp viewer/orbit_camera.cpp viewer/render_worker.cpp)
  target_link_libraries(beamcast_viewer_core PUBLIC beamcast_engine)
  add_executable(beamcast-view
    viewer/main.cpp viewer/viewer.cpp viewer/viewer_bench.cpp viewer/panel.cpp viewer/presenter.cpp
    viewer/window.cpp)
  target_include_directories(beamcast-view PRIVATE ${IMGUI_INCLUDEDIR}/backends)
  # (Its screenshot writes through OpenImageIO directly.)
  target_link_libraries(beamcast-view PRIVATE beamcast_viewer_core glfw PkgConfig::IMGUI bc_oiio)
  add_dependencies(beamcast-view beamcast_image_oiio)
endif()

# --- tests ----------------------------------------------------------------------
option(BEAMCAST_TESTS "Build the test binary" ON)
if(BEAMCAST_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB BC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  # The tests replay the fuzz corpora through the fuzz targets' bodies, which
  # parse command lines with app/args.cpp.
  add_executable(beamcast_tests ${BC_TEST_SOURCES} ${CMAKE_SOURCE_DIR}/fuzz/fuzz_targets.cpp
                 ${CMAKE_SOURCE_DIR}/app/args.cpp)
  # The tests read images back through OpenImageIO directly, to check what the module wrote.
  target_link_libraries(beamcast_tests PRIVATE beamcast_engine bc_oiio GTest::gtest GTest::gtest_main)
  add_dependencies(beamcast_tests beamcast_image_oiio beamcast)
  target_compile_definitions(beamcast_tests PRIVATE
    BC_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BC_BINARY_DIR="${CMAKE_BINARY_DIR}")
  # Validation layers on for every device test; a message fails the test.
  gtest_discover_tests(beamcast_tests
    PROPERTIES ENVIRONMENT "BEAMCAST_VALIDATE=1" TIMEOUT 600
    DISCOVERY_TIMEOUT 60)
  # The viewer's tests: SurfaceEditor and OrbitCamera headless, and the
  # window itself under a virtual X display (Xvfb) against `beamcast render`.
  if(BEAMCAST_VIEWER)
    file(GLOB BC_VIEWER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/viewer/*.cpp)
    add_executable(beamcast_viewer_tests ${BC_VIEWER_TEST_SOURCES})
    target_link_libraries(beamcast_viewer_tests PRIVATE beamcast_viewer_core bc_oiio GTest::gtest GTest::gtest_main)
    target_compile_definitions(beamcast_viewer_tests PRIVATE
      BC_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BC_BINARY_DIR="${CMAKE_BINARY_DIR}")
    add_dependencies(beamcast_viewer_tests beamcast-view beamcast)
    gtest_discover_tests(beamcast_viewer_tests
      PROPERTIES ENVIRONMENT "BEAMCAST_VALIDATE=1" TIMEOUT 600
      DISCOVERY_TIMEOUT 60)
  endif()
endif()
