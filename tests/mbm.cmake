# The MotionBenchMaker reader and `natmo bench mbm` on natmo's own mini
# problem set (tests/data/mbm_mini); the real benchmark data stays out of CI.
natmo_add_test(test_mbm test_mbm.cpp ${PROJECT_SOURCE_DIR}/cli/mbm_problem.cpp
               LIBS natmo::compiler yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(test_mbm PRIVATE ${PROJECT_SOURCE_DIR}/cli)
target_compile_definitions(test_mbm PRIVATE NATMO_EXE="$<TARGET_FILE:natmo>")
add_dependencies(test_mbm natmo)
