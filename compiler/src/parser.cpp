// Recursive-descent parser for grammar/natmo.ebnf. Each parse function is
// headed by the rule it implements. A syntax error throws SyntaxError after
// reporting; the enclosing statement loop catches it and skips to the next
// statement (panic mode), so every statement reports at most one error.
#include "natmo/compiler/parser.hpp"

#include <algorithm>
#include <set>

#include "natmo/compiler/lexer.hpp"

namespace natmo::compiler {

namespace {

using ast::SourceRange;

struct SyntaxError {};

// Bounds on one expression. Every pass over its tree (the checks, lowering,
// differentiation, printing, even its destructor) recurses, so the tree's
// depth must stay far inside the stack: nesting is bounded here, and so is
// the length of a chain like a + b + c + ..., which is as deep as it is long.
constexpr int kMaxExpressionDepth = 100;
constexpr int kMaxExpressionOperations = 1000;

const std::vector<std::string> kTopLevelWords = {"use",  "robot",    "scene",
                                                 "task", "sequence", "import"};
const std::vector<std::string> kSequenceWords = {"step", "expect"};
const std::vector<std::string> kStepClauseWords = {"grasp", "release", "until",
                                                   "then", "else"};
const std::vector<std::string> kTaskWords = {
    "scene",     "start",   "goal",    "orient", "follow", "avoid", "limits",
    "potential", "damping", "gravity", "plant",  "on",     "expect"};
const std::vector<std::string> kRobotWords = {"dh", "gravity", "tool", "joint"};
const std::vector<std::string> kLinkWords = {
    "mass",         "com",      "inertia", "limits", "velocity", "effort",
    "acceleration", "armature", "box",     "sphere", "cylinder"};
const std::vector<std::string> kShapeWords = {"box", "sphere", "cylinder"};
const std::vector<std::string> kShapePropertyWords = {
    "at", "size", "axis", "rpy", "radius", "length"};
const std::vector<std::string> kDhParamWords = {"a", "alpha", "d", "theta"};

bool contains(const std::vector<std::string>& words, std::string_view word) {
  return std::find(words.begin(), words.end(), word) != words.end();
}

std::string join_words(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& word : words) {
    if (!out.empty()) out += ", ";
    out += word;
  }
  return out;
}

class Parser {
 public:
  Parser(const SourceManager& sources, int file, DiagnosticEngine& diags)
      : diags_(diags) {
    const int before = static_cast<int>(diags.diagnostics().size());
    LexResult lexed = lex(sources, file, diags);
    tokens_ = std::move(lexed.tokens);
    file_.file_id = file;
    file_.comments = std::move(lexed.comments);
    // A line with a lexical error gets no syntax error on top of it: the
    // parser's complaint would be a consequence of the same mistake.
    for (std::size_t i = before; i < diags.diagnostics().size(); ++i) {
      lexer_error_lines_.insert(diags.diagnostics()[i].range.begin.line);
    }
  }

  // file = { NEWLINE } { item { NEWLINE } } EOF ;
  ast::File parse_file() {
    while (!at(TokenKind::kEnd)) {
      if (at(TokenKind::kNewline)) {
        advance();
        continue;
      }
      try {
        parse_item();
      } catch (const SyntaxError&) {
        synchronize_top_level();
      }
    }
    return std::move(file_);
  }

  ast::Expr parse_standalone_expression() {
    try {
      expression_operations_ = 0;
      ast::Expr expr = parse_expr();
      if (!at(TokenKind::kEnd) && !at(TokenKind::kNewline)) {
        error(DiagnosticKind::kExtraTokens, peek().range, describe(peek()));
      }
      return expr;
    } catch (const SyntaxError&) {
      return {};
    }
  }

 private:
  // ---- Token access ----

  const Token& peek(int ahead = 0) const {
    const std::size_t i = std::min(pos_ + ahead, tokens_.size() - 1);
    return tokens_[i];
  }
  bool at(TokenKind kind) const { return peek().kind == kind; }
  bool at_word(std::string_view word) const { return peek().is_word(word); }
  const Token& advance() {
    const Token& token = tokens_[pos_];
    if (pos_ + 1 < tokens_.size()) ++pos_;
    return token;
  }
  ast::SourceLoc previous_end() const {
    return pos_ == 0 ? peek().range.begin : tokens_[pos_ - 1].range.end;
  }
  SourceRange from(const ast::SourceLoc& begin) const {
    return {begin, previous_end()};
  }

  // ---- Errors ----

  template <class... Args>
  [[noreturn]] void error(DiagnosticKind kind, const SourceRange& range,
                          Args&&... args) {
    if (!lexer_error_lines_.count(range.begin.line)) {
      diags_.report(kind, range, std::forward<Args>(args)...);
    }
    throw SyntaxError{};
  }
  // Reports `expected WHAT but found ...`, with a did-you-mean note when
  // the token found is a near miss of `keyword`.
  [[noreturn]] void expected(const std::string& what,
                             const std::string& keyword = "") {
    const Token& found = peek();
    if (!lexer_error_lines_.count(found.range.begin.line)) {
      diags_.report(DiagnosticKind::kExpectedToken, found.range, what,
                    describe(found));
      if (!keyword.empty() && found.is(TokenKind::kIdentifier) &&
          !closest_match(std::string(found.text), {keyword}).empty()) {
        diags_.report(DiagnosticKind::kDidYouMean, found.range, keyword);
      }
    }
    throw SyntaxError{};
  }

  const Token& expect(TokenKind kind, const std::string& what = "") {
    if (!at(kind)) expected(what.empty() ? token_kind_name(kind) : what);
    return advance();
  }
  const Token& expect_word(const std::string& word) {
    if (!at_word(word)) expected("`" + word + "`", word);
    return advance();
  }
  // One of `words`, e.g. `revolute` or `prismatic`.
  const Token& expect_one_of(const std::vector<std::string>& words) {
    if (at(TokenKind::kIdentifier) && contains(words, peek().text)) {
      return advance();
    }
    std::string what;
    for (std::size_t i = 0; i < words.size(); ++i) {
      if (i > 0) what += i + 1 == words.size() ? " or " : ", ";
      what += "`" + words[i] + "`";
    }
    std::string near;
    if (at(TokenKind::kIdentifier)) {
      near = closest_match(std::string(peek().text), words);
    }
    expected(what, near);
  }
  ast::Name expect_name(const std::string& what) {
    const Token& token = expect(TokenKind::kIdentifier, what);
    return {std::string(token.text), token.range};
  }

  // A statement ends at a new line, at the `}` of its block or at the end.
  void expect_end_of_statement() {
    if (at(TokenKind::kNewline)) {
      advance();
      return;
    }
    if (at(TokenKind::kRightBrace) || at(TokenKind::kEnd)) return;
    error(DiagnosticKind::kExtraTokens, peek().range, describe(peek()));
  }

  // Skips the rest of a broken statement: up to and including its new line,
  // or up to the `}` that closes the block it is in.
  void synchronize_statement() {
    int depth = 0;
    while (!at(TokenKind::kEnd)) {
      if (at(TokenKind::kLeftBrace)) ++depth;
      if (at(TokenKind::kRightBrace)) {
        if (depth == 0) return;
        --depth;
      }
      if (at(TokenKind::kNewline) && depth == 0) {
        advance();
        return;
      }
      advance();
    }
  }

  // Skips to the next top-level keyword at the start of a line, outside
  // braces.
  void synchronize_top_level() {
    int depth = 0;
    bool line_start = false;
    while (!at(TokenKind::kEnd)) {
      const Token& token = peek();
      if (depth == 0 && line_start && token.is(TokenKind::kIdentifier) &&
          token.range.begin.column == 1 &&
          contains(kTopLevelWords, token.text)) {
        return;
      }
      if (token.is(TokenKind::kLeftBrace)) ++depth;
      if (token.is(TokenKind::kRightBrace) && depth > 0) --depth;
      line_start = token.is(TokenKind::kNewline) ||
                   (token.is(TokenKind::kRightBrace) && depth == 0);
      advance();
    }
  }

  // Runs the statements of a `{ ... }` block; `statement` parses one
  // statement (the current token is its first). Returns the closing range.
  template <class Statement>
  void parse_block(const char* what, const ast::Name& name,
                   const std::vector<std::string>& words, Statement statement) {
    const Token& open = expect(TokenKind::kLeftBrace, "`{`");
    const SourceRange open_range = open.range;
    while (true) {
      if (at(TokenKind::kNewline)) {
        advance();
        continue;
      }
      if (at(TokenKind::kRightBrace)) {
        advance();
        return;
      }
      const Token& token = peek();
      const bool stray_top_level =
          token.is(TokenKind::kIdentifier) && token.range.begin.column == 1 &&
          contains(kTopLevelWords, token.text) && !contains(words, token.text);
      if (at(TokenKind::kEnd) || stray_top_level) {
        diags_.report(DiagnosticKind::kUnclosedBlock, token.range, what,
                      name.text);
        diags_.report(DiagnosticKind::kBlockOpenedHere, open_range, what,
                      name.text);
        return;
      }
      try {
        if (!token.is(TokenKind::kIdentifier) || !contains(words, token.text)) {
          unknown_statement(what, words);
        }
        statement();
        expect_end_of_statement();
      } catch (const SyntaxError&) {
        synchronize_statement();
      }
    }
  }

  [[noreturn]] void unknown_statement(const char* what,
                                      const std::vector<std::string>& words) {
    const Token& token = peek();
    if (!lexer_error_lines_.count(token.range.begin.line)) {
      diags_.report(DiagnosticKind::kUnknownStatement, token.range,
                    describe(token), what, join_words(words));
      if (token.is(TokenKind::kIdentifier)) {
        const std::string near = closest_match(std::string(token.text), words);
        if (!near.empty()) {
          diags_.report(DiagnosticKind::kDidYouMean, token.range, near);
        }
      }
    }
    throw SyntaxError{};
  }

  // ---- Items ----

  // item = import | use_robot | robot_block | scene_block | task_block
  //      | sequence_block ;
  void parse_item() {
    const Token& token = peek();
    if (token.is_word("import")) {
      file_.items.push_back(parse_import());
    } else if (token.is_word("use")) {
      file_.items.push_back(parse_use_robot());
    } else if (token.is_word("robot")) {
      file_.items.push_back(parse_robot_block());
      return;
    } else if (token.is_word("scene")) {
      ast::SceneDecl scene = parse_scene_block();
      const bool from_file = scene.from_file.has_value();
      file_.items.push_back(std::move(scene));
      if (!from_file) return;
    } else if (token.is_word("task")) {
      file_.items.push_back(parse_task_block());
      return;
    } else if (token.is_word("sequence")) {
      file_.items.push_back(parse_sequence_block());
      return;
    } else {
      if (!lexer_error_lines_.count(token.range.begin.line)) {
        diags_.report(DiagnosticKind::kUnknownItem, token.range,
                      describe(token));
        if (token.is(TokenKind::kIdentifier)) {
          const std::string near =
              closest_match(std::string(token.text), kTopLevelWords);
          if (!near.empty()) {
            diags_.report(DiagnosticKind::kDidYouMean, token.range, near);
          }
        }
      }
      throw SyntaxError{};
    }
    expect_end_of_statement();
  }

  // import = "import" STRING ;
  ast::Import parse_import() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Import import;
    const Token& path = expect(TokenKind::kString, "a file name in quotes");
    import.path = {string_value(path), path.range};
    import.range = from(begin);
    return import;
  }

  // use_robot = "use" "robot" ( IDENT | STRING ) [ "tip" ( IDENT | STRING ) ]
  //             [ "at" vector [ "rpy" vector ] ]
  //             [ "acceleration" vector ] ;
  ast::UseRobot parse_use_robot() {
    const ast::SourceLoc begin = advance().range.begin;
    expect_word("robot");
    ast::UseRobot use;
    if (at(TokenKind::kString)) {
      const Token& path = advance();
      use.robot = {string_value(path), path.range};
      use.robot_is_string = true;
    } else {
      use.robot = expect_name("a robot name or a URDF path in quotes");
    }
    if (at_word("tip")) {
      advance();
      if (at(TokenKind::kString)) {
        const Token& tip = advance();
        use.tip = ast::Name{string_value(tip), tip.range};
      } else {
        use.tip = expect_name("a link name");
      }
    }
    if (at_word("at")) {
      advance();
      use.at = parse_vector();
      if (at_word("rpy")) {
        advance();
        use.rpy = parse_vector();
      }
    }
    if (at_word("acceleration")) {
      advance();
      use.acceleration = parse_vector();
    }
    use.range = from(begin);
    return use;
  }

  // robot_block = "robot" IDENT "{" { robot_stmt } "}" ;
  ast::RobotDecl parse_robot_block() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::RobotDecl robot;
    robot.name = expect_name("the robot's name");
    parse_block("robot", robot.name, kRobotWords,
                [&] { robot.body.push_back(parse_robot_stmt()); });
    robot.range = from(begin);
    return robot;
  }

  // robot_stmt = "dh" ( "standard" | "modified" ) | "gravity" vector
  //            | "tool" vector [ "rpy" vector ] | dh_joint ;
  ast::RobotStmt parse_robot_stmt() {
    if (at_word("joint")) return parse_dh_joint();
    const Token& key = advance();
    ast::RobotSetting setting;
    setting.key = std::string(key.text);
    setting.key_range = key.range;
    if (setting.key == "dh") {
      setting.word = std::string(expect_one_of({"standard", "modified"}).text);
    } else if (setting.key == "gravity") {
      setting.vector = parse_vector();
    } else {  // tool
      setting.vector = parse_vector();
      if (at_word("rpy")) {
        advance();
        setting.rpy = parse_vector();
      }
    }
    setting.range = from(key.range.begin);
    return setting;
  }

  // dh_joint = "joint" ( "revolute" | "prismatic" ) { dh_param } [ link_body ]
  // ; dh_param = ( "a" | "alpha" | "d" | "theta" ) quantity ;
  ast::DhJoint parse_dh_joint() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::DhJoint joint;
    joint.prismatic =
        expect_one_of({"revolute", "prismatic"}).text == "prismatic";
    while (at(TokenKind::kIdentifier) && contains(kDhParamWords, peek().text)) {
      const Token& key = advance();
      joint.params.push_back(
          {std::string(key.text), key.range, parse_quantity()});
    }
    if (at(TokenKind::kLeftBrace)) {
      parse_link_body(joint);
    } else if (at(TokenKind::kIdentifier) && !at(TokenKind::kNewline)) {
      const std::string near =
          closest_match(std::string(peek().text), kDhParamWords);
      expected("a DH parameter (a, alpha, d, theta), `{` or a new line", near);
    }
    joint.range = from(begin);
    return joint;
  }

  // link_body = "{" { link_stmt } "}" ;
  // link_stmt = "mass" quantity | "com" vector | "inertia" ( vector | matrix )
  //           | "limits" quantity "to" quantity | "velocity" quantity
  //           | "effort" quantity | "acceleration" quantity
  //           | "armature" quantity | shape ;
  void parse_link_body(ast::DhJoint& joint) {
    const ast::Name name{"joint", peek().range};
    parse_block("joint", name, kLinkWords, [&] {
      if (contains(kShapeWords, peek().text)) {
        joint.collisions.push_back(parse_shape(/*named=*/false));
        return;
      }
      const Token& key = advance();
      ast::LinkProperty property;
      property.key = std::string(key.text);
      property.key_range = key.range;
      if (property.key == "com") {
        property.vector = parse_vector();
      } else if (property.key == "inertia") {
        if (at(TokenKind::kLeftBracket) &&
            peek(1).is(TokenKind::kLeftBracket)) {
          property.matrix = parse_matrix();
        } else {
          property.vector = parse_vector();
        }
      } else if (property.key == "limits") {
        property.lower = parse_quantity();
        expect_word("to");
        property.upper = parse_quantity();
      } else {
        property.quantity = parse_quantity();
      }
      property.range = from(key.range.begin);
      joint.properties.push_back(std::move(property));
    });
  }

  // scene_block = "scene" IDENT ( "{" { scene_stmt } "}" | "from" STRING ) ;
  // scene_stmt  = NEWLINE | object NEWLINE ;
  ast::SceneDecl parse_scene_block() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::SceneDecl scene;
    scene.name = expect_name("the scene's name");
    if (at_word("from")) {
      advance();
      const Token& path = expect(TokenKind::kString, "a file name in quotes");
      scene.from_file = ast::Name{string_value(path), path.range};
    } else {
      if (!at(TokenKind::kLeftBrace)) expected("`{` or `from`", "from");
      parse_block("scene", scene.name, kShapeWords, [&] {
        scene.objects.push_back(parse_shape(/*named=*/true));
      });
    }
    scene.range = from(begin);
    return scene;
  }

  // object      = ( "box" | "sphere" | "cylinder" ) IDENT shape_props ;
  // shape       = ( "box" | "sphere" | "cylinder" ) shape_props ;
  // shape_props = { ( "at" | "size" | "axis" | "rpy" ) vector
  //               | ( "radius" | "length" ) quantity } ;
  ast::Shape parse_shape(bool named) {
    const Token& kind = advance();
    ast::Shape shape;
    shape.kind = kind.text == "box"      ? ast::ShapeKind::kBox
                 : kind.text == "sphere" ? ast::ShapeKind::kSphere
                                         : ast::ShapeKind::kCylinder;
    if (named) {
      // `sphere at [...]`: the name is missing, not called "at".
      if (at(TokenKind::kIdentifier) &&
          contains(kShapePropertyWords, peek().text) &&
          (peek(1).is(TokenKind::kLeftBracket) ||
           peek(1).is(TokenKind::kNumber) || peek(1).is(TokenKind::kMinus))) {
        expected("the object's name");
      }
      shape.name = expect_name("the object's name");
    }
    while (at(TokenKind::kIdentifier) &&
           contains(kShapePropertyWords, peek().text)) {
      const Token& key = advance();
      ast::ShapeProperty property;
      property.key = std::string(key.text);
      property.key_range = key.range;
      if (property.key == "radius" || property.key == "length") {
        property.quantity = parse_quantity();
      } else {
        property.vector = parse_vector();
      }
      property.range = from(key.range.begin);
      shape.properties.push_back(std::move(property));
    }
    if (at(TokenKind::kIdentifier)) {
      const std::string near =
          closest_match(std::string(peek().text), kShapePropertyWords);
      expected("a shape property (at, size, axis, rpy, radius, length)", near);
    }
    shape.range = from(kind.range.begin);
    return shape;
  }

  // task_block = "task" IDENT "{" { task_stmt } "}" ;
  ast::TaskDecl parse_task_block() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::TaskDecl task;
    task.name = expect_name("the task's name");
    parse_block("task", task.name, kTaskWords,
                [&] { task.body.push_back(parse_task_stmt()); });
    task.range = from(begin);
    return task;
  }

  // sequence_block = "sequence" IDENT "{" { sequence_stmt } "}" ;
  // sequence_stmt  = NEWLINE | ( step | expect ) NEWLINE ;
  ast::SequenceDecl parse_sequence_block() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::SequenceDecl sequence;
    sequence.name = expect_name("the sequence's name");
    parse_block("sequence", sequence.name, kSequenceWords, [&] {
      if (at_word("step")) {
        sequence.body.push_back(parse_step());
      } else {
        sequence.body.push_back(parse_expect(true));
      }
    });
    sequence.range = from(begin);
    return sequence;
  }

  // step = "step" IDENT [ grasp | "release" ] [ "until" criterion ]
  //        [ "then" ( IDENT | "end" ) ] [ "else" ( IDENT | "stop" ) ] ;
  ast::Step parse_step() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Step step;
    step.task = expect_name("a task's name");
    if (at_word("grasp")) {
      step.grasp = parse_grasp();
    } else if (at_word("release")) {
      advance();
      step.release = true;
    }
    if (at_word("until")) {
      advance();
      step.until = parse_criterion();
    }
    if (at_word("then")) {
      advance();
      step.then = expect_name("a later step's task or `end`");
    }
    if (at_word("else")) {
      advance();
      step.otherwise = expect_name("a later step's task or `stop`");
    }
    if (at(TokenKind::kIdentifier)) {
      const std::string near =
          closest_match(std::string(peek().text), kStepClauseWords);
      expected("`grasp`, `release`, `until`, `then`, `else` or a new line",
               near);
    }
    step.range = from(begin);
    return step;
  }

  // grasp = "grasp" quantity [ "com" vector ] [ "inertia" gain ] [ "known" ] ;
  ast::Grasp parse_grasp() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Grasp grasp;
    grasp.payload.mass = parse_quantity();
    if (at_word("com")) {
      advance();
      grasp.payload.com = parse_vector();
    }
    if (at_word("inertia")) {
      advance();
      grasp.payload.inertia = parse_gain();
    }
    if (at_word("known")) {
      advance();
      grasp.known = true;
    }
    grasp.payload.range = from(begin);
    grasp.range = grasp.payload.range;
    return grasp;
  }

  // criterion = "converged" [ "within" quantity ] | "time" quantity
  //           | "stalled" [ "as" IDENT ] ;
  ast::StepCriterion parse_criterion() {
    using Kind = ast::StepCriterion::Kind;
    const ast::SourceLoc begin = peek().range.begin;
    ast::StepCriterion criterion;
    const std::string word(
        expect_one_of({"converged", "time", "stalled"}).text);
    if (word == "converged") {
      criterion.kind = Kind::kConverged;
      if (at_word("within")) {
        advance();
        criterion.time = parse_quantity();
      }
    } else if (word == "time") {
      criterion.kind = Kind::kTime;
      criterion.time = parse_quantity();
    } else {
      criterion.kind = Kind::kStalled;
      if (at_word("as")) {
        advance();
        criterion.stall_class =
            expect_name("a stall class (e.g. plant_mismatch)");
      }
    }
    criterion.range = from(begin);
    return criterion;
  }

  // task_stmt = scene_ref | start | goal | orient | follow | avoid | limits
  //           | potential | damping | gravity | plant | on_stall | on_limit
  //           | expect ;
  ast::TaskStmt parse_task_stmt() {
    const Token& key = peek();
    if (key.is_word("scene")) return parse_scene_ref();
    if (key.is_word("start")) return parse_start();
    if (key.is_word("goal")) return parse_goal();
    if (key.is_word("orient")) return parse_orient();
    if (key.is_word("follow")) return parse_follow();
    if (key.is_word("avoid")) return parse_avoid();
    if (key.is_word("limits")) return parse_limits();
    if (key.is_word("potential")) return parse_potential();
    if (key.is_word("damping")) return parse_damping();
    if (key.is_word("gravity")) return parse_gravity();
    if (key.is_word("plant")) return parse_plant();
    if (key.is_word("on") && peek(1).is_word("limit")) return parse_on_limit();
    if (key.is_word("on")) return parse_on_stall();
    return parse_expect();
  }

  // scene_ref = "scene" IDENT ;
  ast::SceneRef parse_scene_ref() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::SceneRef ref;
    ref.scene = expect_name("a scene name");
    ref.range = from(begin);
    return ref;
  }

  // start = "start" "q" vector ;
  ast::Start parse_start() {
    const ast::SourceLoc begin = advance().range.begin;
    expect_word("q");
    ast::Start start;
    start.q = parse_vector();
    start.range = from(begin);
    return start;
  }

  // goal  = "goal" ( "q" vector | point "at" vector ) "stiffness" gain
  //         [ speed ] ;
  // point = "point" "on" IDENT [ "offset" vector ] | IDENT ;
  ast::TaskStmt parse_goal() {
    const ast::SourceLoc begin = advance().range.begin;
    if (at_word("q")) {
      advance();
      ast::JointGoal goal;
      goal.q = parse_vector();
      expect_word("stiffness");
      goal.stiffness = parse_gain();
      if (at_word("speed")) goal.speed = parse_speed();
      goal.range = from(begin);
      return goal;
    }
    ast::PointGoal goal;
    goal.point = parse_point("`q`, a frame name (e.g. tip) or `point on LINK`");
    expect_word("at");
    goal.target = parse_vector();
    expect_word("stiffness");
    goal.stiffness = parse_gain();
    if (at_word("speed")) goal.speed = parse_speed();
    goal.range = from(begin);
    return goal;
  }

  // point = "point" "on" IDENT [ "offset" vector ] | IDENT ;
  ast::PointRef parse_point(const char* what) {
    ast::PointRef point;
    const ast::SourceLoc begin = peek().range.begin;
    if (at_word("point")) {
      advance();
      expect_word("on");
      point.explicit_point = true;
      point.frame = expect_name("a link name");
      if (at_word("offset")) {
        advance();
        point.offset = parse_vector();
      }
    } else {
      point.frame = expect_name(what);
    }
    point.range = from(begin);
    return point;
  }

  // speed = "speed" ( "limits" | quantity [ "/" UNIT ] ) ;  (UNIT: s)
  ast::SpeedClause parse_speed() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::SpeedClause speed;
    if (at_word("limits")) {
      advance();
      speed.limits = true;
    } else {
      speed.value = parse_quantity();
      if (at(TokenKind::kSlash)) {
        advance();
        expect_word("s");
        speed.per_second = true;
      }
    }
    speed.range = from(begin);
    return speed;
  }

  // orient = "orient" IDENT "to" "rpy" vector "stiffness" gain ;
  ast::Orient parse_orient() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Orient orient;
    orient.frame = expect_name("a frame name (e.g. tip)");
    expect_word("to");
    expect_word("rpy");
    orient.rpy = parse_vector();
    expect_word("stiffness");
    orient.stiffness = parse_gain();
    orient.range = from(begin);
    return orient;
  }

  // follow = "follow" point "along" matrix "stiffness" quantity
  //          "pull" quantity ;
  ast::Follow parse_follow() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Follow follow;
    follow.point = parse_point("a frame name (e.g. tip) or `point on LINK`");
    expect_word("along");
    if (!at(TokenKind::kLeftBracket)) {
      expected("a list of points like [[0.4, 0, 0.5], [0.5, 0, 0.5]]");
    }
    follow.curve = parse_matrix();
    expect_word("stiffness");
    follow.stiffness = parse_quantity();
    expect_word("pull");
    follow.pull = parse_quantity();
    follow.range = from(begin);
    return follow;
  }

  // avoid = "avoid" ( "scene" | IDENT ) "influence" quantity "gain" quantity ;
  ast::Avoid parse_avoid() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Avoid avoid;
    avoid.target = expect_name("`scene` or a scene object's name");
    avoid.whole_scene = avoid.target.text == "scene";
    expect_word("influence");
    avoid.influence = parse_quantity();
    expect_word("gain");
    avoid.gain = parse_quantity();
    avoid.range = from(begin);
    return avoid;
  }

  // limits = "limits" "margin" quantity "gain" quantity ;
  ast::LimitsBarrier parse_limits() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::LimitsBarrier limits;
    expect_word("margin");
    limits.margin = parse_quantity();
    expect_word("gain");
    limits.gain = parse_quantity();
    limits.range = from(begin);
    return limits;
  }

  // potential = "potential" IDENT "=" expr ;
  ast::Potential parse_potential() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Potential potential;
    potential.name = expect_name("the potential's name");
    expect(TokenKind::kEquals, "`=`");
    expression_operations_ = 0;
    potential.body = parse_expr();
    potential.range = from(begin);
    return potential;
  }

  // damping = "damping" gain ;
  ast::Damping parse_damping() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Damping damping;
    damping.gain = parse_gain();
    damping.range = from(begin);
    return damping;
  }

  // gravity = "gravity" ( "compensate" | "none"
  //                     | "adaptive" [ "rate" quantity ] [ "identify" quantity
  //                     ]
  //                                  [ "bound" quantity ] ) ;
  ast::GravityMode parse_gravity() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::GravityMode mode;
    const std::string_view word =
        expect_one_of({"compensate", "none", "adaptive"}).text;
    mode.compensate = word != "none";
    mode.adaptive = word == "adaptive";
    if (mode.adaptive) {
      if (at_word("rate")) {
        advance();
        mode.rate = parse_quantity();
      }
      if (at_word("identify")) {
        advance();
        mode.identify = parse_quantity();
      }
      if (at_word("bound")) {
        advance();
        mode.bound = parse_quantity();
      }
    }
    mode.range = from(begin);
    return mode;
  }

  // plant = "plant" ( "payload" quantity [ "com" vector ] [ "inertia" gain ]
  //                 | "stops" | "friction" ) ;
  ast::TaskStmt parse_plant() {
    const ast::SourceLoc begin = advance().range.begin;
    const std::string_view what =
        expect_one_of({"payload", "stops", "friction"}).text;
    if (what != "payload") {
      ast::PlantFeature feature;
      feature.kind = what == "stops" ? ast::PlantFeature::Kind::kStops
                                     : ast::PlantFeature::Kind::kFriction;
      feature.range = from(begin);
      return feature;
    }
    ast::PlantPayload payload;
    payload.mass = parse_quantity();
    if (at_word("com")) {
      advance();
      payload.com = parse_vector();
    }
    if (at_word("inertia")) {
      advance();
      payload.inertia = parse_gain();
    }
    if (!payload.inertia && at(TokenKind::kIdentifier)) {
      std::vector<std::string> words = {"inertia"};
      if (!payload.com) words.insert(words.begin(), "com");
      const std::string near = closest_match(std::string(peek().text), words);
      expected(payload.com ? "`inertia` or a new line"
                           : "`com`, `inertia` or a new line",
               near);
    }
    payload.range = from(begin);
    return payload;
  }

  // on_stall = "on" "stall" "replan" [ "ahead" ] [ "with" IDENT ]
  //            [ "within" quantity ] [ "attempts" quantity ] ;
  ast::OnStall parse_on_stall() {
    const ast::SourceLoc begin = advance().range.begin;
    expect_word("stall");
    expect_word("replan");
    ast::OnStall stall;
    if (at_word("ahead")) {
      advance();
      stall.ahead = true;
    }
    if (at_word("with")) {
      advance();
      stall.planner = expect_name("a planner name (e.g. rrtconnect)");
    }
    if (at_word("within")) {
      advance();
      stall.within = parse_quantity();
    }
    if (at_word("attempts")) {
      advance();
      stall.attempts = parse_quantity();
    }
    if (at(TokenKind::kIdentifier)) {
      std::vector<std::string> words = {"within", "attempts"};
      if (stall.planner.text.empty()) words.insert(words.begin(), "with");
      const bool bare = !stall.ahead && stall.planner.text.empty() &&
                        !stall.within && !stall.attempts;
      if (bare) words.insert(words.begin(), "ahead");
      const std::string near = closest_match(std::string(peek().text), words);
      expected(bare ? "`ahead`, `with`, `within`, `attempts` or a new line"
                    : "`with`, `within`, `attempts` or a new line",
               near);
    }
    stall.range = from(begin);
    return stall;
  }

  // on_limit = "on" "limit" ( "stop" | "report" | "govern" ) ;
  ast::OnLimit parse_on_limit() {
    const ast::SourceLoc begin = advance().range.begin;
    expect_word("limit");
    ast::OnLimit on_limit;
    const Token& action = expect_one_of({"stop", "report", "govern"});
    on_limit.action = {std::string(action.text), action.range};
    on_limit.range = from(begin);
    return on_limit;
  }

  // expect = "expect" ( "converged" [ "within" quantity ]
  //                     [ "tolerance" quantity [ "," quantity ] ] [ sampling ]
  //                   | "no" "collision" [ sampling ]
  //                   | "stalled" [ "as" IDENT ]
  //                   | "energy" "nonincreasing" [ "tolerance" quantity ]
  //                   | "replans" LE quantity
  //                   | "status" IDENT
  //                   | "final" "q" "near" vector "tolerance" quantity
  //                   | "max" "torque" LE quantity
  //                   | "tube" LE quantity
  //                   | "within" "limits"
  //                   | "estimate" "tolerance" quantity [ sampling ]
  //                   | "outcome" IDENT ) ;
  //
  // In a sequence: "expect" [ "in" IDENT ] ( ... as above ) ;
  ast::Expect parse_expect(bool in_sequence = false) {
    using Kind = ast::Expect::Kind;
    const ast::SourceLoc begin = advance().range.begin;
    ast::Expect result;
    if (in_sequence && at_word("in")) {
      advance();
      result.step = expect_name("a step's task");
    }
    const std::string word(
        expect_one_of({"converged", "no", "stalled", "energy", "replans",
                       "status", "final", "max", "tube", "within", "estimate",
                       "outcome"})
            .text);
    if (word == "converged") {
      result.kind = Kind::kConverged;
      if (at_word("within")) {
        advance();
        result.within = parse_quantity();
      }
      if (at_word("tolerance")) {
        advance();
        result.tolerance = parse_quantity();
        if (at(TokenKind::kComma)) {
          advance();
          result.second_tolerance = parse_quantity();
        }
      }
      if (at_word("from")) result.sampling = parse_sampling();
      if (at(TokenKind::kIdentifier)) {
        const std::string near = closest_match(std::string(peek().text),
                                               {"within", "tolerance", "from"});
        expected("`within`, `tolerance`, `from` or a new line", near);
      }
    } else if (word == "no") {
      result.kind = Kind::kNoCollision;
      expect_word("collision");
      if (at_word("from")) result.sampling = parse_sampling();
      if (at(TokenKind::kIdentifier)) {
        expected("`from` or a new line", "from");
      }
    } else if (word == "stalled") {
      result.kind = Kind::kStalled;
      if (at_word("as")) {
        advance();
        result.word = expect_name("a stall class (e.g. local_minimum)");
      } else if (at(TokenKind::kIdentifier)) {
        expected("`as` or a new line", "as");
      }
    } else if (word == "energy") {
      result.kind = Kind::kEnergyNonincreasing;
      expect_word("nonincreasing");
      if (at_word("tolerance")) {
        advance();
        result.tolerance = parse_quantity();
      } else if (at(TokenKind::kIdentifier)) {
        expected("`tolerance` or a new line", "tolerance");
      }
    } else if (word == "replans") {
      result.kind = Kind::kReplans;
      expect(TokenKind::kLessEqual, "`<=`");
      result.bound = parse_quantity();
    } else if (word == "status") {
      result.kind = Kind::kStatus;
      result.word = expect_name("a run status (e.g. converged)");
    } else if (word == "final") {
      result.kind = Kind::kFinalQNear;
      expect_word("q");
      expect_word("near");
      result.q = parse_vector();
      expect_word("tolerance");
      result.tolerance = parse_quantity();
    } else if (word == "tube") {
      result.kind = Kind::kTube;
      expect(TokenKind::kLessEqual, "`<=`");
      result.bound = parse_quantity();
    } else if (word == "within") {
      result.kind = Kind::kWithinLimits;
      expect_word("limits");
    } else if (word == "outcome") {
      result.kind = Kind::kOutcome;
      result.word =
          expect_name("a sequence outcome (completed, recovered, failed)");
    } else if (word == "estimate") {
      result.kind = Kind::kEstimate;
      expect_word("tolerance");
      result.tolerance = parse_quantity();
      if (at_word("from")) result.sampling = parse_sampling();
    } else {  // max
      result.kind = Kind::kMaxTorque;
      expect_word("torque");
      expect(TokenKind::kLessEqual, "`<=`");
      result.bound = parse_quantity();
    }
    result.range = from(begin);
    return result;
  }

  // sampling = "from" quantity "random" "starts" [ "within" "limits" ]
  //            "seed" quantity ;
  ast::Sampling parse_sampling() {
    const ast::SourceLoc begin = advance().range.begin;
    ast::Sampling sampling;
    sampling.count = parse_quantity();
    expect_word("random");
    expect_word("starts");
    if (at_word("within")) {
      advance();
      expect_word("limits");
      sampling.within_limits = true;
    }
    if (!at_word("seed")) {
      // The seed is required: a sampled expectation must be repeatable.
      expected(sampling.within_limits ? "`seed`" : "`within limits` or `seed`",
               "seed");
    }
    advance();
    sampling.seed = parse_quantity();
    sampling.range = from(begin);
    return sampling;
  }

  // ---- Values ----

  // gain = quantity | diag | matrix ;
  // diag = "diag" "(" quantity { "," quantity } [ "," ] ")" ;
  ast::Gain parse_gain() {
    const ast::SourceLoc begin = peek().range.begin;
    ast::Gain gain;
    if (at_word("diag")) {
      advance();
      gain.kind = ast::Gain::Kind::kDiag;
      expect(TokenKind::kLeftParen, "`(`");
      do {
        if (at(TokenKind::kRightParen) && !gain.diag.empty()) break;
        gain.diag.push_back(parse_quantity());
      } while (at(TokenKind::kComma) && (advance(), true));
      expect(TokenKind::kRightParen, "`,` or `)`");
    } else if (at(TokenKind::kLeftBracket)) {
      gain.kind = ast::Gain::Kind::kMatrix;
      gain.matrix = parse_matrix();
    } else if (at(TokenKind::kNumber) || at(TokenKind::kMinus) ||
               at(TokenKind::kPlus)) {
      gain.scalar = parse_quantity();
    } else {
      const std::string near =
          at(TokenKind::kIdentifier)
              ? closest_match(std::string(peek().text), {"diag"})
              : "";
      expected("a number, `diag(...)` or a matrix `[[...], ...]`", near);
    }
    gain.range = from(begin);
    return gain;
  }

  // matrix = "[" vector { [ "," ] vector } "]" ;
  ast::Matrix parse_matrix() {
    const ast::SourceLoc begin = expect(TokenKind::kLeftBracket).range.begin;
    ast::Matrix matrix;
    if (!at(TokenKind::kLeftBracket)) {
      expected("`[` starting the first row of a matrix like [[1, 0], [0, 1]]");
    }
    while (at(TokenKind::kLeftBracket)) {
      matrix.rows.push_back(parse_vector());
      if (at(TokenKind::kComma)) advance();
    }
    expect(TokenKind::kRightBracket, "`[` (another row) or `]`");
    matrix.range = from(begin);
    return matrix;
  }

  // vector = "[" [ quantity { "," quantity } [ "," ] ] "]" ;
  ast::Vector parse_vector() {
    ast::Vector vector;
    if (!at(TokenKind::kLeftBracket)) expected("a vector like [0, 0, 0]");
    const ast::SourceLoc begin = advance().range.begin;
    while (!at(TokenKind::kRightBracket)) {
      vector.elements.push_back(parse_quantity());
      if (at(TokenKind::kComma)) {
        advance();
        continue;
      }
      if (!at(TokenKind::kRightBracket)) expected("`,` or `]`");
    }
    advance();
    vector.range = from(begin);
    return vector;
  }

  // quantity = [ "-" | "+" ] NUMBER [ UNIT ] ;
  ast::Quantity parse_quantity() {
    const ast::SourceLoc begin = peek().range.begin;
    ast::Quantity quantity;
    double sign = 1.0;
    if (at(TokenKind::kMinus) || at(TokenKind::kPlus)) {
      sign = at(TokenKind::kMinus) ? -1.0 : 1.0;
      quantity.text = std::string(advance().text);
    }
    const Token& number = expect(TokenKind::kNumber, "a number");
    quantity.text += std::string(number.text);
    quantity.value = sign * number.number;
    if (at(TokenKind::kIdentifier)) {
      if (auto unit = ast::unit_from_name(std::string(peek().text))) {
        quantity.unit = *unit;
        advance();
      }
    }
    quantity.range = from(begin);
    return quantity;
  }

  // ---- Expressions ----

  ast::Expr make(ast::ExprKind kind, const ast::SourceLoc& begin) const {
    ast::Expr expr;
    expr.kind = kind;
    expr.range = from(begin);
    return expr;
  }
  ast::Expr binary(char op, ast::Expr lhs, ast::Expr rhs) const {
    ast::Expr expr;
    expr.kind = ast::ExprKind::kBinary;
    expr.op = op;
    expr.range = {lhs.range.begin, rhs.range.end};
    expr.args.push_back(std::move(lhs));
    expr.args.push_back(std::move(rhs));
    return expr;
  }

  // One more operator (a sign, a binary operator or a call) at the next
  // token. q[i] and tip.x are variables to the user and are not counted.
  void count_operation() {
    if (++expression_operations_ > kMaxExpressionOperations) {
      error(DiagnosticKind::kExpressionTooLong, peek().range,
            kMaxExpressionOperations);
    }
  }

  // Counts one level of nesting for its lifetime.
  class NestingLevel {
   public:
    explicit NestingLevel(Parser& parser) : parser_(parser) {
      if (++parser_.expression_depth_ > kMaxExpressionDepth) {
        --parser_.expression_depth_;  // no destructor after a throw here
        parser_.error(DiagnosticKind::kExpressionTooDeep, parser_.peek().range,
                      kMaxExpressionDepth);
      }
    }
    ~NestingLevel() { --parser_.expression_depth_; }
    NestingLevel(const NestingLevel&) = delete;
    NestingLevel& operator=(const NestingLevel&) = delete;

   private:
    Parser& parser_;
  };

  // expr = term { ( "+" | "-" ) term } ;
  ast::Expr parse_expr() {
    ast::Expr lhs = parse_term();
    while (at(TokenKind::kPlus) || at(TokenKind::kMinus)) {
      count_operation();
      const char op = advance().text[0];
      lhs = binary(op, std::move(lhs), parse_term());
    }
    return lhs;
  }

  // term = unary { ( "*" | "/" ) unary } ;
  ast::Expr parse_term() {
    ast::Expr lhs = parse_unary();
    while (at(TokenKind::kStar) || at(TokenKind::kSlash)) {
      count_operation();
      const char op = advance().text[0];
      lhs = binary(op, std::move(lhs), parse_unary());
    }
    return lhs;
  }

  // unary = ( "-" | "+" ) unary | power ;
  // Every recursion of the expression rules passes through here, so the
  // nesting is counted here only.
  ast::Expr parse_unary() {
    const NestingLevel level(*this);
    if (at(TokenKind::kMinus) || at(TokenKind::kPlus)) {
      count_operation();
      const Token& op = advance();
      ast::Expr operand = parse_unary();
      ast::Expr expr;
      expr.kind = ast::ExprKind::kUnary;
      expr.op = op.text[0];
      expr.range = {op.range.begin, operand.range.end};
      expr.args.push_back(std::move(operand));
      return expr;
    }
    return parse_power();
  }

  // power = postfix [ "^" unary ] ;
  ast::Expr parse_power() {
    ast::Expr base = parse_postfix();
    if (at(TokenKind::kCaret)) {
      count_operation();
      advance();
      return binary('^', std::move(base), parse_unary());
    }
    return base;
  }

  // postfix = primary { "[" expr "]" | "." IDENT } ;
  ast::Expr parse_postfix() {
    ast::Expr expr = parse_primary();
    while (true) {
      if (at(TokenKind::kLeftBracket)) {
        advance();
        ast::Expr index = parse_expr();
        expect(TokenKind::kRightBracket, "`]`");
        ast::Expr indexed;
        indexed.kind = ast::ExprKind::kIndex;
        indexed.range = from(expr.range.begin);
        indexed.args.push_back(std::move(expr));
        indexed.args.push_back(std::move(index));
        expr = std::move(indexed);
      } else if (at(TokenKind::kDot)) {
        advance();
        const Token& field =
            expect(TokenKind::kIdentifier, "a coordinate (x, y or z)");
        ast::Expr member;
        member.kind = ast::ExprKind::kMember;
        member.text = std::string(field.text);
        member.name_range = field.range;
        member.range = from(expr.range.begin);
        member.args.push_back(std::move(expr));
        expr = std::move(member);
      } else {
        return expr;
      }
    }
  }

  // primary = NUMBER [ UNIT ] | IDENT [ "(" [ expr { "," expr } ] ")" ]
  //         | "(" expr ")" ;
  ast::Expr parse_primary() {
    const ast::SourceLoc begin = peek().range.begin;
    if (at(TokenKind::kNumber)) {
      const Token& number = advance();
      ast::Expr expr;
      expr.kind = ast::ExprKind::kNumber;
      expr.number = number.number;
      expr.text = std::string(number.text);
      if (at(TokenKind::kIdentifier)) {
        if (auto unit = ast::unit_from_name(std::string(peek().text))) {
          expr.unit = *unit;
          advance();
        }
      }
      expr.range = from(begin);
      return expr;
    }
    if (at(TokenKind::kIdentifier)) {
      const Token& name = advance();
      ast::Expr expr;
      expr.text = std::string(name.text);
      expr.name_range = name.range;
      if (at(TokenKind::kLeftParen)) {
        count_operation();
        advance();
        expr.kind = ast::ExprKind::kCall;
        if (!at(TokenKind::kRightParen)) {
          expr.args.push_back(parse_expr());
          while (at(TokenKind::kComma)) {
            advance();
            expr.args.push_back(parse_expr());
          }
        }
        expect(TokenKind::kRightParen, "`,` or `)`");
      } else {
        expr.kind = ast::ExprKind::kName;
      }
      expr.range = from(begin);
      return expr;
    }
    if (at(TokenKind::kLeftParen)) {
      advance();
      ast::Expr inner = parse_expr();
      expect(TokenKind::kRightParen, "`)`");
      inner.range = from(begin);
      return inner;
    }
    expected("an expression (a number, a name or `(`)");
  }

  DiagnosticEngine& diags_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  ast::File file_;
  std::set<int> lexer_error_lines_;
  int expression_depth_ = 0;
  int expression_operations_ = 0;
};

}  // namespace

ast::File parse(const SourceManager& sources, int file,
                DiagnosticEngine& diags) {
  return Parser(sources, file, diags).parse_file();
}

ast::Expr parse_expression(const SourceManager& sources, int file,
                           DiagnosticEngine& diags) {
  return Parser(sources, file, diags).parse_standalone_expression();
}

}  // namespace natmo::compiler
