cmake_minimum_required(VERSION 3.25)
project(sdmvs VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SDMVS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SDMVS_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(SDMVS_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)

find_package(OpenCL 3.0 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d ximgproc)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(CGAL REQUIRED)
include(CGAL_Eigen3_support)
find_package(nanoflann REQUIRED)

# MPI (Open MPI from libopenmpi-dev): `sdmvs run` under mpirun / srun spreads the views over
# ranks. On by default when MPI is found; the MPI code lives in src/dist/mpi_*.cpp only, and
# without it src/dist/mpi_unavailable.cpp makes --mpi a clear error.
enable_language(C)  # FindMPI's C component probes with the C compiler
find_package(MPI COMPONENTS C QUIET)
option(SDMVS_WITH_MPI "Build the MPI scale-out (needs libopenmpi-dev)" ${MPI_C_FOUND})
if(SDMVS_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "SDMVS_WITH_MPI=ON but no MPI was found: install libopenmpi-dev or "
                      "configure with -DSDMVS_WITH_MPI=OFF")
endif()
message(STATUS "sdmvs: MPI scale-out ${SDMVS_WITH_MPI}")

# --- kernels: every *.cl of a folder is embedded into a target as a string map ---------------
# sdmvs_embed_kernels(<output.cpp> <folder> <namespace> <function>)
function(sdmvs_embed_kernels output dir namespace function)
  file(GLOB kernel_files CONFIGURE_DEPENDS ${dir}/*.cl)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${output} -DKERNEL_DIR=${dir} -DNAMESPACE=${namespace}
            -DFUNCTION=${function} -P ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
    DEPENDS ${kernel_files} ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
    COMMENT "Embedding OpenCL kernels of ${dir}")
endfunction()
set(SDMVS_EMBEDDED_KERNELS ${CMAKE_BINARY_DIR}/generated/embedded_kernels.cpp)
sdmvs_embed_kernels(${SDMVS_EMBEDDED_KERNELS} ${CMAKE_SOURCE_DIR}/kernels sdmvs::ocl
                    EmbeddedKernelSources)

# --- library ---------------------------------------------------------------------------------
file(GLOB_RECURSE SDMVS_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
# Developer knob: folders of src/ left out of this build tree (e.g. "geometry" while it is being
# written by someone else). Empty for every real build.
set(SDMVS_DEV_EXCLUDE "" CACHE STRING "src/ subfolders to leave out (development only)")
foreach(dir ${SDMVS_DEV_EXCLUDE})
  list(FILTER SDMVS_SOURCES EXCLUDE REGEX "/src/${dir}/")
endforeach()
if(SDMVS_WITH_MPI)
  list(FILTER SDMVS_SOURCES EXCLUDE REGEX "/src/dist/mpi_unavailable\\.cpp$")
else()
  list(FILTER SDMVS_SOURCES EXCLUDE REGEX "/src/dist/mpi_cluster\\.cpp$")
endif()
# Sanitizer builds (preset asan) compile the sources that include CGAL with ASan but without
# UBSan: UBSan makes such a unit about 3x slower to build (poisson_surface.cpp: 56 s CPU with
# ASan alone, 168 s with ASan + UBSan, 28 s plain), these units are thin wrappers whose code is
# CGAL's templates, and the one UBSan report in them is inside CGAL 5.5's headers
# (Poisson_reconstruction_function.h:265 binds a reference to *nullptr in Cell_hint::get()).
option(SDMVS_CGAL_UNITS_WITHOUT_UBSAN "Compile the sources that include CGAL with -fno-sanitize=undefined" OFF)
function(sdmvs_cgal_units_without_ubsan)
  if(SDMVS_CGAL_UNITS_WITHOUT_UBSAN)
    foreach(src ${ARGN})
      file(STRINGS ${src} cgal_include REGEX "^#include <CGAL/" LIMIT_COUNT 1)
      if(cgal_include)
        set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS -fno-sanitize=undefined)
      endif()
    endforeach()
  endif()
endfunction()
sdmvs_cgal_units_without_ubsan(${SDMVS_SOURCES})
add_library(sdmvs STATIC ${SDMVS_SOURCES} ${SDMVS_EMBEDDED_KERNELS})
target_include_directories(sdmvs PUBLIC ${CMAKE_SOURCE_DIR}/include PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_definitions(sdmvs PUBLIC SDMVS_VERSION="${PROJECT_VERSION}"
  PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)
target_link_libraries(sdmvs PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  Threads::Threads PRIVATE OpenCL::OpenCL CGAL::CGAL CGAL::Eigen3_support nanoflann::nanoflann)
target_compile_options(sdmvs PRIVATE -Wall -Wextra)
# The scalar twins of the kernels round every product and sum on its own, like the kernels
# (kernels/common.cl: FP_CONTRACT OFF), whatever -march a build picks.
file(GLOB SDMVS_REFERENCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/mvs/reference/*.cpp)
set_source_files_properties(${SDMVS_REFERENCE_SOURCES} PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
if(SDMVS_WITH_MPI)
  # MPI's headers and flags only where MPI is used, so that every other object compiles (and
  # hits ccache) exactly as in a build without MPI. The C API only: OMPI_SKIP_MPICXX keeps
  # Open MPI's deprecated C++ bindings out.
  target_link_libraries(sdmvs PRIVATE $<LINK_ONLY:MPI::MPI_C>)
  get_target_property(SDMVS_MPI_INCLUDES MPI::MPI_C INTERFACE_INCLUDE_DIRECTORIES)
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/dist/mpi_cluster.cpp PROPERTIES
    INCLUDE_DIRECTORIES "${SDMVS_MPI_INCLUDES}"
    COMPILE_DEFINITIONS "OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
endif()

# --- applications ----------------------------------------------------------------------------
if(EXISTS ${CMAKE_SOURCE_DIR}/apps/sdmvs.cpp)
  add_executable(sdmvs_cli apps/sdmvs.cpp apps/cli_flags.cpp)
  set_target_properties(sdmvs_cli PROPERTIES OUTPUT_NAME sdmvs)
  target_link_libraries(sdmvs_cli PRIVATE sdmvs CLI11::CLI11)
  install(TARGETS sdmvs_cli RUNTIME DESTINATION bin)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/apps/sdmvs-synth.cpp)
  add_executable(sdmvs-synth apps/sdmvs-synth.cpp)
  target_link_libraries(sdmvs-synth PRIVATE sdmvs CLI11::CLI11)
  install(TARGETS sdmvs-synth RUNTIME DESTINATION bin)
endif()

if(SDMVS_BUILD_BENCH)
  # The matching cost's inner loop alone (bench_sampling and its test): benchmark code, not the
  # library's.
  set(SDMVS_SAMPLING_KERNELS ${CMAKE_BINARY_DIR}/generated/sampling_kernels.cpp)
  sdmvs_embed_kernels(${SDMVS_SAMPLING_KERNELS} ${CMAKE_SOURCE_DIR}/bench/sampling sdmvs
                      SamplingKernelSources)
  add_library(sdmvs_bench_sampling STATIC bench/sampling/sampling_ceiling.cpp
              bench/sampling/sampling_ceiling_reference.cpp ${SDMVS_SAMPLING_KERNELS})
  target_include_directories(sdmvs_bench_sampling PUBLIC ${CMAKE_SOURCE_DIR}/bench
                             ${CMAKE_SOURCE_DIR}/src)
  target_compile_definitions(sdmvs_bench_sampling PUBLIC
    CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)
  target_link_libraries(sdmvs_bench_sampling PUBLIC sdmvs OpenCL::OpenCL)
  set_source_files_properties(bench/sampling/sampling_ceiling_reference.cpp PROPERTIES
                              COMPILE_OPTIONS -ffp-contract=off)
  # Child runs of the sdmvs binary on the shared scenes, scored (bench_suite, ablation).
  add_library(sdmvs_bench_support STATIC bench/support/scene_runs.cpp)
  target_include_directories(sdmvs_bench_support PUBLIC ${CMAKE_SOURCE_DIR}/bench ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(sdmvs_bench_support PUBLIC sdmvs)
  file(GLOB SDMVS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${SDMVS_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    # Benchmarks may time single kernels, so they see the internal headers too.
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(${name} PRIVATE sdmvs_bench_sampling sdmvs_bench_support CLI11::CLI11)
    target_compile_definitions(${name} PRIVATE SDMVS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
endif()

if(SDMVS_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# --- tests: one executable per folder of tests/ (tests/io -> test_io), so a folder under
# construction never blocks the others from linking ----------------------------------------
if(SDMVS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Thin kernels that expose the PatchMatch building blocks to the kernel-vs-twin tests.
  set(SDMVS_TEST_KERNELS ${CMAKE_BINARY_DIR}/generated/test_kernels.cpp)
  sdmvs_embed_kernels(${SDMVS_TEST_KERNELS} ${CMAKE_SOURCE_DIR}/tests/kernels/cl sdmvs::test
                      TestKernelSources)
  add_library(sdmvs_test_support STATIC tests/test_support.cpp ${SDMVS_TEST_KERNELS})
  target_include_directories(sdmvs_test_support PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(sdmvs_test_support PUBLIC
    SDMVS_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SDMVS_BINARY_DIR="${CMAKE_BINARY_DIR}"
    CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)
  target_link_libraries(sdmvs_test_support PUBLIC sdmvs OpenCL::OpenCL GTest::gtest_main)
  # The sanitizer preset leaves out the groups that drive the command-line binary end to end
  # (they repeat what the unit tests cover under the sanitizers, at several minutes of CI).
  set(SDMVS_TEST_GROUPS_EXCLUDE "" CACHE STRING "test groups (tests/<group>/) not to build, ;-separated")
  file(GLOB SDMVS_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*)
  foreach(dir ${SDMVS_TEST_DIRS})
    get_filename_component(group_name ${dir} NAME)
    if(IS_DIRECTORY ${dir} AND NOT group_name IN_LIST SDMVS_TEST_GROUPS_EXCLUDE)
      file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${dir}/*_test.cpp)
      if(srcs)
        get_filename_component(group ${dir} NAME)
        add_executable(test_${group} ${srcs})
        sdmvs_cgal_units_without_ubsan(${srcs})
        target_link_libraries(test_${group} PRIVATE sdmvs_test_support)
        # Some tests run the command-line programs.
        foreach(app sdmvs_cli sdmvs-synth)
          if(TARGET ${app})
            add_dependencies(test_${group} ${app})
          endif()
        endforeach()
        gtest_discover_tests(test_${group}
          PROPERTIES ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;SDMVS_CACHE_DIR=${CMAKE_BINARY_DIR}/kernel-cache"
          DISCOVERY_TIMEOUT 60)
      endif()
    endif()
  endforeach()
  # The benchmark's sampling workload against its twin (bench/sampling).
  if(TARGET sdmvs_bench_sampling)
    add_executable(test_bench bench/sampling/sampling_ceiling_test.cpp)
    target_link_libraries(test_bench PRIVATE sdmvs_test_support sdmvs_bench_sampling)
    gtest_discover_tests(test_bench
      PROPERTIES ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache;SDMVS_CACHE_DIR=${CMAKE_BINARY_DIR}/kernel-cache"
      DISCOVERY_TIMEOUT 60)
  endif()
  # The fuzz-regression test runs each input through the fuzz targets' own harness.
  if(TARGET test_fuzzregress)
    target_include_directories(test_fuzzregress PRIVATE ${CMAKE_SOURCE_DIR}/fuzz)
  endif()
endif()
