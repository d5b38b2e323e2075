# Curves (`follow`): sampling, projection, the curve potential's gradient,
# the law's fast path against the reference evaluator.
natmo_add_test(test_curve ${CMAKE_CURRENT_LIST_DIR}/test_curve.cpp)
