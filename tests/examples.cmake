# The example tasks in tasks/, each run on the simulated arm with what it
# must show.
function(natmo_example name task status)
  cmake_parse_arguments(ARG "" "STALL_CLASS;ARGS;MAX_ERROR;MIN_ERROR;REPLANS;REPLAN_OUTCOME" "" ${ARGN})
  add_test(NAME example_${name}
           COMMAND ${CMAKE_COMMAND} -DNATMO=$<TARGET_FILE:natmo>
                   -DTASK=${PROJECT_SOURCE_DIR}/tasks/${task} -DSTATUS=${status}
                   -DSTALL_CLASS=${ARG_STALL_CLASS} "-DARGS=${ARG_ARGS}"
                   -DMAX_ERROR=${ARG_MAX_ERROR} -DMIN_ERROR=${ARG_MIN_ERROR}
                   -DREPLANS=${ARG_REPLANS} -DREPLAN_OUTCOME=${ARG_REPLAN_OUTCOME}
                   -P ${CMAKE_CURRENT_LIST_DIR}/scripts/run_example.cmake)
endfunction()

natmo_example(puma560_joint_goal puma560_joint_goal.natmo converged)
natmo_example(panda_speed panda_speed.natmo converged)
natmo_example(panda_reach panda_reach.natmo converged MAX_ERROR 0.001)
# `follow`: along a 5-point spline to its end, within 1 mm of it.
natmo_example(panda_follow panda_follow.natmo converged MAX_ERROR 0.001)
natmo_example(planar2r_out_of_reach planar2r_out_of_reach.natmo stalled
              STALL_CLASS singularity ARGS "--duration|30")
natmo_example(planar2r_local_minimum planar2r_local_minimum.natmo stalled
              STALL_CLASS local_minimum)
# An unknown 2 kg payload: the stiffness holds its weight, m g / k = 4.9 cm.
# The limit governor does not know the payload either (the arm falls faster
# than it predicts and passes a velocity limit within 0.24 s, a stop under
# `on limit govern`), so this run only reports the limits.
natmo_example(panda_payload_unknown panda_payload.natmo stalled
              STALL_CLASS plant_mismatch ARGS "--payload|2|--limits|report"
              MIN_ERROR 0.04 MAX_ERROR 0.06)
natmo_example(panda_payload_compensated panda_payload.natmo converged
              ARGS "--payload|2|--payload-known" MAX_ERROR 0.001)
# A sequence: reach, grasp an unknown 2 kg, carry it to the place pose under
# adaptive gravity, release, retreat (the last step's goal error in rad).
natmo_example(panda_pick_place panda_pick_place.natmo converged
              MAX_ERROR 0.0002)
# Replanning on stall: a shelf board and a U-shaped trap are each resolved by
# one replan; a post that cuts joint space in two makes the planner time out.
natmo_example(panda_shelf panda_shelf.natmo converged
              REPLANS 1 REPLAN_OUTCOME reached MAX_ERROR 0.01)
natmo_example(planar_u_trap planar_u_trap.natmo converged
              REPLANS 1 REPLAN_OUTCOME reached MAX_ERROR 0.001)
natmo_example(planar2r_planner_timeout planar2r_planner_timeout.natmo
              planner_timeout REPLANS 3 REPLAN_OUTCOME planner_timeout)

# Every shipped task file is in natmo fmt's canonical form.
add_test(NAME fmt_task_files
         COMMAND ${CMAKE_COMMAND} -DNATMO=$<TARGET_FILE:natmo>
                 -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_LIST_DIR}/scripts/fmt_check.cmake)
