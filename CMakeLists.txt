cmake_minimum_required(VERSION 3.20)
project(cpm_petsc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
option(CPM_ENABLE_TESTING "Build the unit and MPI tests" ON)
option(CPM_DOUBLE_STENCILS "Store the WLS stencil coefficients in double instead of single precision (include/cpm/wls/wls_stencil.hpp)" OFF)

find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc>=3.18)
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "cpm-petsc needs a parallel HDF5 (Debian: libhdf5-openmpi-dev); found a serial one at ${HDF5_INCLUDE_DIRS}")
endif()

# PETSc must come with hypre: the default PPE preconditioner is BoomerAMG.
find_file(CPM_PETSCCONF petscconf.h PATHS ${PETSC_INCLUDE_DIRS} NO_DEFAULT_PATH)
if(NOT CPM_PETSCCONF)
  message(FATAL_ERROR "petscconf.h not found in ${PETSC_INCLUDE_DIRS}")
endif()
file(STRINGS ${CPM_PETSCCONF} CPM_PETSC_HYPRE REGEX "define PETSC_HAVE_HYPRE 1")
if(NOT CPM_PETSC_HYPRE)
  message(FATAL_ERROR "PETSc at ${PETSC_INCLUDE_DIRS} was built without hypre (PETSC_HAVE_HYPRE missing); cpm-petsc needs hypre BoomerAMG")
endif()

# the git revision is taken at every build (cmake/version.cmake), not frozen at configure time
set(CPM_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/cpm/core/version.hpp)
execute_process(COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CPM_VERSION_HEADER} -DVERSION=${PROJECT_VERSION}
                -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake)
add_custom_target(cpm_version ALL
                  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CPM_VERSION_HEADER} -DVERSION=${PROJECT_VERSION}
                          -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
                  BYPRODUCTS ${CPM_VERSION_HEADER} COMMENT "" VERBATIM)

add_subdirectory(src)
if(CPM_ENABLE_TESTING)
  enable_testing()
  add_subdirectory(tests)
endif()
