# The TextMate grammar (grammar/natmo.tmLanguage.json): structure, includes,
# and the highlighting of every keyword, unit, function and comment.
natmo_add_test(test_textmate test_textmate.cpp
  LIBS natmo::compiler nlohmann_json::nlohmann_json)
