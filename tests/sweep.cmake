# natmo sweep: the engine (samplers, intervals, stopping rule, a stall basin
# against a fine grid) and the command (options, the Theorem 1 bound, the
# same CSV for any split of the samples).
natmo_add_test(test_sweep test_sweep.cpp LIBS natmo::compiler)

set(NATMO_SWEEP_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/scripts/sweep_check.cmake)
foreach(check options theorem1 shards)
  add_test(NAME sweep_${check}
           COMMAND ${CMAKE_COMMAND} -DNATMO=$<TARGET_FILE:natmo>
                   -DSOURCE=${PROJECT_SOURCE_DIR} -DCHECK=${check}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/sweep_${check}
                   -P ${NATMO_SWEEP_SCRIPT})
endforeach()
# Under mpirun: only when CMake found MPI (cli/CMakeLists.txt).
if(NATMO_HAVE_MPI)
  find_program(NATMO_MPIEXEC NAMES mpirun mpiexec)
  if(NATMO_MPIEXEC)
    add_test(NAME sweep_mpi
             COMMAND ${CMAKE_COMMAND} -DNATMO=$<TARGET_FILE:natmo>
                     -DSOURCE=${PROJECT_SOURCE_DIR} -DCHECK=mpi
                     -DMPIEXEC=${NATMO_MPIEXEC}
                     -DWORK=${CMAKE_CURRENT_BINARY_DIR}/sweep_mpi
                     -P ${NATMO_SWEEP_SCRIPT})
    # mpirun refuses root (CI containers) without these, and the test asks
    # for 2 ranks whatever the cores.
    set(mpi_environment OMPI_ALLOW_RUN_AS_ROOT=1
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
        OMPI_MCA_btl=self,vader,tcp)
    # Open MPI leaves its own allocations (and its unloaded plug-ins') at
    # exit; the sweep's code is leak-checked by sweep_shards.
    if(NATMO_SANITIZE MATCHES "address")
      list(APPEND mpi_environment ASAN_OPTIONS=detect_leaks=0)
    endif()
    set_tests_properties(sweep_mpi PROPERTIES ENVIRONMENT "${mpi_environment}")
  endif()
endif()
