# libFuzzer targets for the file readers (-DSDMVS_BUILD_FUZZERS=ON, clang only; run them with
# scripts/fuzz.sh). Only the reader sources are compiled, instrumented for coverage and with
# ASan + UBSan, so a fuzz build does not rebuild the whole library (CGAL, OpenCL host code).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SDMVS_BUILD_FUZZERS needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}; "
                      "configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(SDMVS_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)

# The readers and what they call. A reader that starts to use another source file shows up
# here as an undefined symbol at link time; add the file.
add_library(sdmvs_fuzz_readers STATIC
  ${CMAKE_SOURCE_DIR}/src/io/colmap_model.cpp
  ${CMAKE_SOURCE_DIR}/src/io/dense_map_io.cpp
  ${CMAKE_SOURCE_DIR}/src/io/mvsnet.cpp
  ${CMAKE_SOURCE_DIR}/src/io/ply.cpp
  ${CMAKE_SOURCE_DIR}/src/core/camera.cpp
  ${CMAKE_SOURCE_DIR}/src/core/image.cpp
  ${CMAKE_SOURCE_DIR}/src/core/model.cpp
  ${CMAKE_SOURCE_DIR}/src/util/atomic_file.cpp
  ${CMAKE_SOURCE_DIR}/src/util/binary_io.cpp)
target_include_directories(sdmvs_fuzz_readers PUBLIC ${CMAKE_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(sdmvs_fuzz_readers PUBLIC ${SDMVS_FUZZ_SANITIZE}
                       PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(sdmvs_fuzz_readers PUBLIC -fsanitize=address,undefined)
target_link_libraries(sdmvs_fuzz_readers PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads)

set(SDMVS_FUZZ_TARGETS colmap_cameras_txt colmap_images_txt colmap_points3d_txt
    colmap_cameras_bin colmap_images_bin colmap_points3d_bin mvsnet_cam mvsnet_pair dense_map ply)
add_custom_target(fuzzers)
foreach(name ${SDMVS_FUZZ_TARGETS})
  add_executable(fuzz_${name} ${CMAKE_SOURCE_DIR}/fuzz/fuzz_target.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE SDMVS_FUZZ_TARGET="${name}")
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE sdmvs_fuzz_readers)
  add_dependencies(fuzzers fuzz_${name})
endforeach()

# Writes fuzz/seeds/ again from the library's writers (a plain program, no libFuzzer main).
add_executable(fuzz_make_seeds ${CMAKE_SOURCE_DIR}/fuzz/make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE sdmvs_fuzz_readers)
add_dependencies(fuzzers fuzz_make_seeds)
