# The checks of natmo sweep (tests/sweep.cmake), one per CHECK:
#   options   bad options exit 2 with a message naming the option;
#   theorem1  a Theorem 1 task: no stall in 500 samples, the interval's upper
#             bound below 1 %;
#   shards    --jobs 1, --jobs 2 and --shard 1/3, 2/3, 3/3 merged: the same
#             samples.csv (and summary.json);
#   mpi       mpirun -n 2: the same samples.csv as --jobs 1.
#   -DNATMO=... -DSOURCE=<source dir> -DCHECK=... -DWORK=<scratch dir>
#   [-DMPIEXEC=mpirun]
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(ball ${SOURCE}/tasks/planar2r_local_minimum.natmo)
# Small and short: planar2r, 2 s per sample, a stopping rule in batches.
set(small ${ball} --vary damping=2,10 --starts 24 --duration 2 --quiet
    --precision 0.35 --batch 8 --sampler halton --seed 5)

function(sweep expect_code)
  execute_process(COMMAND ${NATMO} sweep ${ARGN} OUTPUT_VARIABLE out
                  ERROR_VARIABLE err RESULT_VARIABLE code)
  if(NOT code EQUAL expect_code)
    message(FATAL_ERROR "natmo sweep ${ARGN}: exit ${code}, expected ${expect_code}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
endfunction()

function(same a b)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${a} ${b}
                  RESULT_VARIABLE differ)
  if(differ)
    file(READ ${a} ta)
    file(READ ${b} tb)
    message(FATAL_ERROR "${a} and ${b} differ:\n${ta}\n---\n${tb}")
  endif()
endfunction()

if(CHECK STREQUAL "options")
  foreach(case
      "--starts|0|--starts"
      "--vary|damping|--vary 'damping'"
      "--vary|dampin=1,2|not a property of task trapped"
      "--vary|damping=1,x|not a number"
      "--vary|damping=[1;2;3]|3 values given"
      "--vary|damping=-1|damping"
      "--sampler|sobol|--sampler"
      "--start-region|everywhere|--start-region"
      "--targets|cube:1|--targets"
      "--targets|box:0,0,0|half widths"
      "--targets|sphere:-1|radius"
      "--shard|4/3|--shard"
      "--shard|1of3|--shard"
      "--precision|0|--precision"
      "--design|latin|--design"
      "--grid|5|need --targets"
      "--limits|never|--limits"
      "--control-period|0.0015|--control-period"
      "--target-goal|tip|need --targets")
    string(REPLACE "|" ";" parts "${case}")
    list(POP_BACK parts message)
    sweep(2 ${ball} --quiet --starts 2 ${parts})
    string(FIND "${err}" "${message}" at)
    if(at LESS 0)
      message(FATAL_ERROR "natmo sweep ${parts}: the message does not say '${message}':\n${err}")
    endif()
  endforeach()
  sweep(2 --quiet)
  sweep(2 merge ${WORK}/none --out ${WORK}/merged)
  # Two designs of axes: paired needs as many values on every axis.
  sweep(2 ${ball} --quiet --starts 2 --vary damping=1,2
        --vary goal_tip.stiffness=5 --design paired)
elseif(CHECK STREQUAL "theorem1")
  # Uniform starts over the whole joint range of planar2r; 500 samples give
  # an upper bound of z^2 / (500 + z^2) = 0.76 % when none stalls.
  sweep(0 ${SOURCE}/tests/conformance/theorem1/planar2r_full_gains.natmo
        --starts 500 --quiet --out ${WORK}/t1)
  file(READ ${WORK}/t1/summary.json summary)
  string(JSON stalls GET "${summary}" cells 0 stalls)
  string(JSON upper GET "${summary}" cells 0 stall_interval 1)
  string(JSON converged GET "${summary}" cells 0 outcomes converged count)
  if(NOT stalls EQUAL 0 OR NOT upper LESS 0.01 OR NOT converged EQUAL 500)
    message(FATAL_ERROR "Theorem 1 task: ${stalls} stalls, upper bound ${upper}, ${converged}/500 converged\n${out}")
  endif()
elseif(CHECK STREQUAL "shards")
  sweep(0 ${small} --jobs 1 --out ${WORK}/one)
  sweep(0 ${small} --jobs 2 --out ${WORK}/two)
  same(${WORK}/one/samples.csv ${WORK}/two/samples.csv)
  foreach(k 1 2 3)
    sweep(0 ${small} --jobs 2 --shard ${k}/3 --out ${WORK}/shard${k})
  endforeach()
  sweep(0 merge ${WORK}/shard3 ${WORK}/shard1 ${WORK}/shard2/summary.json
        --out ${WORK}/merged)
  same(${WORK}/one/samples.csv ${WORK}/merged/samples.csv)
  same(${WORK}/one/summary.json ${WORK}/merged/summary.json)
  # Incomplete, or shards of another sweep: refused.
  sweep(2 merge ${WORK}/shard1 ${WORK}/shard2 --out ${WORK}/bad)
  sweep(2 merge ${WORK}/shard1 ${WORK}/shard1 ${WORK}/shard2 --out ${WORK}/bad)
  file(READ ${WORK}/one/samples.csv csv)
  string(FIND "${csv}" "cell,damping,sample,q0_joint1" header)
  if(NOT header EQUAL 0)
    message(FATAL_ERROR "samples.csv header:\n${csv}")
  endif()
  foreach(f report.html summary.json)
    if(NOT EXISTS ${WORK}/one/${f})
      message(FATAL_ERROR "no ${f}")
    endif()
  endforeach()
elseif(CHECK STREQUAL "mpi")
  sweep(0 ${small} --jobs 1 --out ${WORK}/one)
  execute_process(COMMAND ${MPIEXEC} -n 2 ${NATMO} sweep ${small} --jobs 1
                          --out ${WORK}/mpi
                  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE code)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "mpirun -n 2 natmo sweep: exit ${code}\n${out}\n${err}")
  endif()
  string(FIND "${err}" "x 2 processes" two)
  if(two LESS 0)
    message(FATAL_ERROR "mpirun -n 2: not 2 processes:\n${err}")
  endif()
  same(${WORK}/one/samples.csv ${WORK}/mpi/samples.csv)
  # And without the stopping rule (one gather at the end).
  sweep(0 ${ball} --starts 10 --duration 1 --quiet --out ${WORK}/plain)
  execute_process(COMMAND ${MPIEXEC} -n 2 ${NATMO} sweep ${ball} --starts 10
                          --duration 1 --quiet --out ${WORK}/mpi_plain
                  RESULT_VARIABLE code)
  same(${WORK}/plain/samples.csv ${WORK}/mpi_plain/samples.csv)
else()
  message(FATAL_ERROR "unknown CHECK '${CHECK}'")
endif()
