# The MotionBenchMaker reader and `natmo bench mbm` on natmo's own mini
# problem set (tests/data/mbm_mini); the real benchmark data stays out of CI.
natmo_add_test(test_mbm test_mbm.cpp
               LIBS natmo::mbm natmo::compiler nlohmann_json::nlohmann_json)
target_compile_definitions(test_mbm PRIVATE NATMO_EXE="$<TARGET_FILE:natmo>")
add_dependencies(test_mbm natmo)
