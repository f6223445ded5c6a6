find_package(GTest REQUIRED)
set(CPM_MPIEXEC_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMPI_MCA_mpi_yield_when_idle=1;OMPI_MCA_hwloc_base_binding_policy=none")

# Serial unit test: unit.<module>.<topic>
function(cpm_add_unit_test module topic)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  set(exe test_${module}_${topic})
  add_executable(${exe} unit/${module}/test_${topic}.cpp)
  target_link_libraries(${exe} PRIVATE ${T_LIBS} GTest::gtest_main)
  add_test(NAME unit.${module}.${topic} COMMAND ${exe})
  set_tests_properties(unit.${module}.${topic} PROPERTIES LABELS unit TIMEOUT 120 ENVIRONMENT "${CPM_MPIEXEC_ENV}")
endfunction()

# MPI test run at each rank count: mpi.<module>.<topic>.np<N>; the harness initialises PETSc.
function(cpm_add_mpi_test module topic)
  cmake_parse_arguments(T "" "" "LIBS;RANKS" ${ARGN})
  set(exe test_mpi_${module}_${topic})
  add_executable(${exe} mpi/${module}/test_${topic}.cpp harness/gtest_petsc_main.cpp)
  target_link_libraries(${exe} PRIVATE ${T_LIBS} GTest::gtest)
  foreach(n ${T_RANKS})
    set(name mpi.${module}.${topic}.np${n})
    add_test(NAME ${name} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${n} --oversubscribe ${MPIEXEC_PREFLAGS} $<TARGET_FILE:${exe}> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(${name} PROPERTIES LABELS "mpi;np${n}" PROCESSORS ${n} TIMEOUT 300 ENVIRONMENT "${CPM_MPIEXEC_ENV}")
  endforeach()
endfunction()

cpm_add_unit_test(case case_loader LIBS cpm_case)
# the shipped case files are loaded from the source tree
target_compile_definitions(test_case_case_loader PRIVATE CPM_CASES_DIR="${PROJECT_SOURCE_DIR}/cases")
cpm_add_unit_test(case flume_geometry LIBS cpm_case)
cpm_add_unit_test(core memory LIBS cpm_core)
cpm_add_unit_test(wave solitary LIBS cpm_wave)
cpm_add_unit_test(probes probe_math LIBS cpm_probes)
cpm_add_unit_test(wls stencil LIBS cpm_wls cpm_geometry)
cpm_add_unit_test(surface arc LIBS cpm_surface)
cpm_add_unit_test(geometry generation LIBS cpm_geometry cpm_case)
cpm_add_unit_test(neighbors neighbor_list LIBS cpm_neighbors)

cpm_add_mpi_test(decomp halo LIBS cpm_decomp cpm_neighbors RANKS 1 2 3)
cpm_add_mpi_test(ppe assembly LIBS cpm_time cpm_geometry cpm_case RANKS 1 2 3)
cpm_add_mpi_test(time velocity_jumps LIBS cpm_time RANKS 1 2 3)

# Bad input: every tests/errors/NAME.yaml must fail with the message in NAME.expected, before any output.
file(GLOB error_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/errors/*.yaml)
foreach(f ${error_cases})
  get_filename_component(name ${f} NAME_WE)
  add_test(NAME errors.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/errors/check_error_case.sh $<TARGET_FILE:cpm_petsc> ${f}
                   ${CMAKE_CURRENT_SOURCE_DIR}/errors/${name}.expected ${CMAKE_CURRENT_BINARY_DIR}/errors_out/${name})
  set_tests_properties(errors.${name} PROPERTIES LABELS errors TIMEOUT 60 ENVIRONMENT "${CPM_MPIEXEC_ENV}")
endforeach()

# A short coverage-guided fuzz of the case loader (clang libFuzzer + ASan/UBSan), after replaying
# tests/fuzz/regressions; the hour-long run is `tests/fuzz/fuzz.sh 3600` (docs/reliability.md).
add_test(NAME fuzz.case_loader COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz.sh 60 ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz.case_loader PROPERTIES LABELS fuzz TIMEOUT 400)

# Bad command lines: tests/errors/cmdline/NAME.args (words, @ROOT@ = the source tree) must fail
# with the text of NAME.expected, before any output.
file(GLOB cmdline_cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/errors/cmdline/*.args)
foreach(f ${cmdline_cases})
  get_filename_component(name ${f} NAME_WE)
  add_test(NAME errors.cmdline.${name}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/errors/check_cmdline_case.sh $<TARGET_FILE:cpm_petsc> ${f}
                   ${CMAKE_CURRENT_SOURCE_DIR}/errors/cmdline/${name}.expected ${CMAKE_CURRENT_BINARY_DIR}/errors_out/cmdline_${name} ${PROJECT_SOURCE_DIR})
  set_tests_properties(errors.cmdline.${name} PROPERTIES LABELS errors TIMEOUT 60 ENVIRONMENT "${CPM_MPIEXEC_ENV}")
endforeach()
