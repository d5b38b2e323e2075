#include "natmo/compiler/formatter.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <iterator>
#include <variant>

#include "natmo/compiler/overloaded.hpp"

namespace natmo::compiler {

std::string format_quantity(const ast::Quantity& q) {
  if (q.unit == ast::Unit::kNone) return q.text;
  return q.text + " " + ast::unit_name(q.unit);
}

std::string format_vector(const ast::Vector& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.elements.size(); ++i) {
    if (i > 0) out += ", ";
    out += format_quantity(v.elements[i]);
  }
  return out + "]";
}

namespace {

// Layout marks in a statement's text, resolved by Emitter::entry: the
// column to align continuation rows at, and a new line aligned there; a new
// line indented one step past the statement, and one at the statement.
constexpr char kAlignColumn = '\x01';
constexpr char kAlignedLine = '\x02';
constexpr char kNestedLine = '\x03';
constexpr char kStatementLine = '\x04';

// Whether each row of a matrix starts on a later line than the previous
// row ends: the source wrote it one row per line.
bool one_row_per_line(const ast::Matrix& m) {
  if (m.rows.size() < 2) return false;
  for (std::size_t i = 1; i < m.rows.size(); ++i) {
    if (m.rows[i].range.begin.line <= m.rows[i - 1].range.end.line) {
      return false;
    }
  }
  return true;
}

// Whether the source wrote a matrix as a block: `[` ending its line, the
// rows one per line below it, and `]` on a line of its own.
bool written_as_block(const ast::Matrix& m) {
  return one_row_per_line(m) &&
         m.rows.front().range.begin.line > m.range.begin.line &&
         m.range.end.line > m.rows.back().range.end.line;
}

// `[[a, b], [c, d]]` on one line; with `keep_rows`, a source written one row
// per line keeps that: each row under the first, or, written as a block,
// each row indented one step and `]` back at the statement.
std::string format_matrix(const ast::Matrix& m, bool keep_rows = false) {
  if (keep_rows && written_as_block(m)) {
    std::string out = "[";
    for (std::size_t i = 0; i < m.rows.size(); ++i) {
      if (i > 0) out += ",";
      out += std::string("\n") + kNestedLine + format_vector(m.rows[i]);
    }
    return out + "\n" + kStatementLine + "]";
  }
  const bool rows = keep_rows && one_row_per_line(m);
  std::string out = "[";
  if (rows) out += kAlignColumn;
  for (std::size_t i = 0; i < m.rows.size(); ++i) {
    if (i > 0) out += rows ? std::string(",\n") + kAlignedLine : ", ";
    out += format_vector(m.rows[i]);
  }
  return out + "]";
}

// A gain in a statement: a matrix keeps its rows on their own lines.
std::string format_statement_gain(const ast::Gain& g) {
  if (g.kind == ast::Gain::Kind::kMatrix) return format_matrix(g.matrix, true);
  return format_gain(g);
}

// Binding strength of an expression's top operator.
int precedence(const ast::Expr& e) {
  switch (e.kind) {
    case ast::ExprKind::kBinary:
      if (e.op == '+' || e.op == '-') return 1;
      if (e.op == '*' || e.op == '/') return 2;
      return 4;  // ^
    case ast::ExprKind::kUnary:
      return 3;
    case ast::ExprKind::kIndex:
    case ast::ExprKind::kMember:
      return 5;
    default:
      return 6;
  }
}

std::string operand(const ast::Expr& e, int at_least) {
  std::string text = format_expr(e);
  return precedence(e) < at_least ? "(" + text + ")" : text;
}

std::string number_text(const ast::Expr& e) {
  if (e.unit == ast::Unit::kNone) return e.text;
  return e.text + " " + ast::unit_name(e.unit);
}

std::string format_shape(const ast::Shape& shape) {
  std::string out = ast::shape_name(shape.kind);
  if (!shape.name.text.empty()) out += " " + shape.name.text;
  for (const ast::ShapeProperty& p : shape.properties) {
    out += " " + p.key + " ";
    out += p.vector ? format_vector(*p.vector) : format_quantity(*p.quantity);
  }
  return out;
}

std::string quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string format_name(const ast::Name& name) {
  // A name that is not an identifier was written as a string.
  const bool ident =
      !name.text.empty() &&
      (std::isalpha(static_cast<unsigned char>(name.text[0])) ||
       name.text[0] == '_') &&
      std::all_of(name.text.begin(), name.text.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
      });
  return ident ? name.text : quote(name.text);
}

std::string format_speed(const std::optional<ast::SpeedClause>& speed) {
  if (!speed) return "";
  if (speed->limits) return " speed limits";
  return " speed " + format_quantity(*speed->value) +
         (speed->per_second ? "/s" : "");
}

// point = "point" "on" IDENT [ "offset" vector ] | IDENT ;
std::string format_point(const ast::PointRef& p) {
  if (!p.explicit_point) return p.frame.text;
  std::string point = "point on " + p.frame.text;
  if (p.offset) point += " offset " + format_vector(*p.offset);
  return point;
}

std::string format_task_stmt(const ast::TaskStmt& stmt) {
  struct Visitor {
    std::string operator()(const ast::SceneRef& s) {
      return "scene " + s.scene.text;
    }
    std::string operator()(const ast::Start& s) {
      return "start q " + format_vector(s.q);
    }
    std::string operator()(const ast::JointGoal& g) {
      return "goal q " + format_vector(g.q) + " stiffness " +
             format_statement_gain(g.stiffness) + format_speed(g.speed);
    }
    std::string operator()(const ast::PointGoal& g) {
      return "goal " + format_point(g.point) + " at " +
             format_vector(g.target) + " stiffness " +
             format_statement_gain(g.stiffness) + format_speed(g.speed);
    }
    std::string operator()(const ast::Orient& o) {
      return "orient " + o.frame.text + " to rpy " + format_vector(o.rpy) +
             " stiffness " + format_statement_gain(o.stiffness);
    }
    std::string operator()(const ast::Follow& f) {
      return "follow " + format_point(f.point) + " along " +
             format_matrix(f.curve, /*keep_rows=*/true) + " stiffness " +
             format_quantity(f.stiffness) + " pull " + format_quantity(f.pull);
    }
    std::string operator()(const ast::Avoid& a) {
      return "avoid " + a.target.text + " influence " +
             format_quantity(a.influence) + " gain " + format_quantity(a.gain);
    }
    std::string operator()(const ast::LimitsBarrier& l) {
      return "limits margin " + format_quantity(l.margin) + " gain " +
             format_quantity(l.gain);
    }
    std::string operator()(const ast::Potential& p) {
      return "potential " + p.name.text + " = " + format_expr(p.body);
    }
    std::string operator()(const ast::Damping& d) {
      return "damping " + format_statement_gain(d.gain);
    }
    std::string operator()(const ast::GravityMode& g) {
      if (g.adaptive) {
        std::string out = "gravity adaptive";
        if (g.rate) out += " rate " + format_quantity(*g.rate);
        if (g.identify) out += " identify " + format_quantity(*g.identify);
        if (g.bound) out += " bound " + format_quantity(*g.bound);
        return out;
      }
      return std::string("gravity ") + (g.compensate ? "compensate" : "none");
    }
    std::string operator()(const ast::PlantPayload& p) {
      std::string out = "plant payload " + format_quantity(p.mass);
      if (p.com) out += " com " + format_vector(*p.com);
      if (p.inertia) out += " inertia " + format_gain(*p.inertia);
      return out;
    }
    std::string operator()(const ast::PlantFeature& p) {
      return p.kind == ast::PlantFeature::Kind::kStops ? "plant stops"
                                                       : "plant friction";
    }
    std::string operator()(const ast::OnStall& s) {
      std::string out = "on stall replan";
      if (s.ahead) out += " ahead";
      if (!s.planner.text.empty()) out += " with " + s.planner.text;
      if (s.within) out += " within " + format_quantity(*s.within);
      if (s.attempts) out += " attempts " + format_quantity(*s.attempts);
      return out;
    }
    std::string operator()(const ast::OnLimit& o) {
      return "on limit " + o.action.text;
    }
    std::string operator()(const ast::Expect& e) {
      using Kind = ast::Expect::Kind;
      std::string out = "expect ";
      if (e.step) out += "in " + e.step->text + " ";
      switch (e.kind) {
        case Kind::kConverged:
          out += "converged";
          if (e.within) out += " within " + format_quantity(*e.within);
          if (e.tolerance) out += " tolerance " + format_quantity(*e.tolerance);
          if (e.second_tolerance)
            out += ", " + format_quantity(*e.second_tolerance);
          break;
        case Kind::kNoCollision:
          out += "no collision";
          break;
        case Kind::kStalled:
          out += "stalled";
          if (e.word) out += " as " + e.word->text;
          break;
        case Kind::kEnergyNonincreasing:
          out += "energy nonincreasing";
          if (e.tolerance) out += " tolerance " + format_quantity(*e.tolerance);
          break;
        case Kind::kReplans:
          out += "replans <= " + format_quantity(*e.bound);
          break;
        case Kind::kStatus:
          out += "status " + e.word->text;
          break;
        case Kind::kFinalQNear:
          out += "final q near " + format_vector(*e.q) + " tolerance " +
                 format_quantity(*e.tolerance);
          break;
        case Kind::kMaxTorque:
          out += "max torque <= " + format_quantity(*e.bound);
          break;
        case Kind::kTube:
          out += "tube <= " + format_quantity(*e.bound);
          break;
        case Kind::kWithinLimits:
          out += "within limits";
          break;
        case Kind::kEstimate:
          out += "estimate tolerance " + format_quantity(*e.tolerance);
          break;
        case Kind::kOutcome:
          out += "outcome " + e.word->text;
          break;
      }
      if (e.sampling) {
        out += " from " + format_quantity(e.sampling->count) + " random starts";
        if (e.sampling->within_limits) out += " within limits";
        out += " seed " + format_quantity(e.sampling->seed);
      }
      return out;
    }
  };
  return std::visit(Visitor{}, stmt);
}

ast::SourceRange task_stmt_range(const ast::TaskStmt& stmt) {
  return std::visit([](const auto& s) { return s.range; }, stmt);
}

namespace {

std::string format_step(const ast::Step& step) {
  std::string out = "step " + step.task.text;
  if (step.grasp) {
    const ast::PlantPayload& p = step.grasp->payload;
    out += " grasp " + format_quantity(p.mass);
    if (p.com) out += " com " + format_vector(*p.com);
    if (p.inertia) out += " inertia " + format_gain(*p.inertia);
    if (step.grasp->known) out += " known";
  }
  if (step.release) out += " release";
  if (step.until) {
    using Kind = ast::StepCriterion::Kind;
    const ast::StepCriterion& u = *step.until;
    out += " until ";
    switch (u.kind) {
      case Kind::kConverged:
        out += "converged";
        if (u.time) out += " within " + format_quantity(*u.time);
        break;
      case Kind::kTime:
        out += "time " + format_quantity(*u.time);
        break;
      case Kind::kStalled:
        out += "stalled";
        if (u.stall_class) out += " as " + u.stall_class->text;
        break;
    }
  }
  if (step.then) out += " then " + step.then->text;
  if (step.otherwise) out += " else " + step.otherwise->text;
  return out;
}

}  // namespace

std::string format_sequence_stmt(const ast::SequenceStmt& stmt) {
  if (const auto* step = std::get_if<ast::Step>(&stmt))
    return format_step(*step);
  return format_task_stmt(ast::TaskStmt(std::get<ast::Expect>(stmt)));
}

ast::SourceRange sequence_stmt_range(const ast::SequenceStmt& stmt) {
  return std::visit([](const auto& s) { return s.range; }, stmt);
}

std::string format_link_property(const ast::LinkProperty& p) {
  std::string out = p.key + " ";
  if (p.key == "limits") {
    return out + format_quantity(*p.lower) + " to " + format_quantity(*p.upper);
  }
  if (p.matrix) return out + format_matrix(*p.matrix, /*keep_rows=*/true);
  if (p.vector) return out + format_vector(*p.vector);
  return out + format_quantity(*p.quantity);
}

// Writes lines with comments re-attached: before each entry, the comments
// that precede it in the source; after it, a trailing comment on its line.
class Emitter {
 public:
  Emitter(const ast::File& file) : comments_(file.comments) {}

  // Starts an entry (a statement, a block header or a closing brace)
  // beginning at `begin`; `blank_before` asks for a separating blank line.
  void entry(int indent, const ast::SourceLoc& begin, const std::string& text,
             const ast::SourceLoc& end, bool blank_before = false) {
    flush_comments_before(indent, begin.offset);
    if ((blank_before || (last_line_ > 0 && begin.line > last_line_ + 1)) &&
        !at_block_start_ && !out_.empty()) {
      blank();
    }
    append_text(indent * 2, text);
    last_line_ = end.line;
    at_block_start_ = false;
    // A trailing comment on the entry's last line.
    while (next_ < comments_.size() && !comments_[next_].own_line &&
           comments_[next_].range.begin.line == end.line &&
           comments_[next_].range.begin.offset >= end.offset) {
      out_ += "  " + comments_[next_].text;
      ++next_;
    }
    out_ += '\n';
  }

  // Indents and writes one entry's text, resolving its layout marks.
  void append_text(int column, const std::string& text) {
    out_.append(column, ' ');
    const int statement = column;
    int align = column;
    for (char c : text) {
      if (c == kAlignColumn) {
        align = column;
      } else if (c == kAlignedLine) {
        out_.append(align, ' ');
        column = align;
      } else if (c == kNestedLine || c == kStatementLine) {
        column = c == kNestedLine ? statement + 2 : statement;
        out_.append(column, ' ');
      } else {
        out_ += c;
        column = c == '\n' ? 0 : column + 1;
      }
    }
  }

  void open_block() { at_block_start_ = true; }
  void flush_comments_before(int indent, int offset) {
    while (next_ < comments_.size() &&
           comments_[next_].range.begin.offset < offset) {
      const ast::Comment& comment = comments_[next_++];
      if (last_line_ > 0 && comment.range.begin.line > last_line_ + 1 &&
          !at_block_start_ && !out_.empty()) {
        blank();
      }
      if (!comment.own_line && !out_.empty() && out_.back() == '\n' &&
          comment.range.begin.line == last_line_) {
        out_.pop_back();
        out_ += "  " + comment.text + '\n';
      } else {
        out_.append(indent * 2, ' ');
        out_ += comment.text + '\n';
      }
      last_line_ = comment.range.end.line;
      at_block_start_ = false;
    }
  }
  void finish() { flush_comments_before(0, 1 << 30); }
  std::string take() { return std::move(out_); }

 private:
  void blank() {
    if (out_.size() >= 2 && out_[out_.size() - 1] == '\n' &&
        out_[out_.size() - 2] == '\n') {
      return;
    }
    out_ += '\n';
  }

  const std::vector<ast::Comment>& comments_;
  std::size_t next_ = 0;
  std::string out_;
  int last_line_ = 0;
  bool at_block_start_ = false;
};

// The `}` of a block ends where the block's range ends.
ast::SourceLoc closing_brace(const ast::SourceRange& range) {
  ast::SourceLoc loc = range.end;
  loc.offset -= 1;
  loc.column -= 1;
  return loc;
}

}  // namespace

std::string format_gain(const ast::Gain& g) {
  switch (g.kind) {
    case ast::Gain::Kind::kScalar:
      return format_quantity(g.scalar);
    case ast::Gain::Kind::kDiag: {
      std::string out = "diag(";
      for (std::size_t i = 0; i < g.diag.size(); ++i) {
        if (i > 0) out += ", ";
        out += format_quantity(g.diag[i]);
      }
      return out + ")";
    }
    case ast::Gain::Kind::kMatrix:
      return format_matrix(g.matrix);
  }
  return "";
}

std::string format_expr(const ast::Expr& e) {
  switch (e.kind) {
    case ast::ExprKind::kNumber:
      return number_text(e);
    case ast::ExprKind::kName:
      return e.text;
    case ast::ExprKind::kCall: {
      std::string out = e.text + "(";
      for (std::size_t i = 0; i < e.args.size(); ++i) {
        if (i > 0) out += ", ";
        out += format_expr(e.args[i]);
      }
      return out + ")";
    }
    case ast::ExprKind::kIndex:
      return operand(e.args[0], 5) + "[" + format_expr(e.args[1]) + "]";
    case ast::ExprKind::kMember:
      return operand(e.args[0], 5) + "." + e.text;
    case ast::ExprKind::kUnary:
      return std::string(1, e.op) + operand(e.args[0], 3);
    case ast::ExprKind::kBinary: {
      if (e.op == '^')
        return operand(e.args[0], 5) + "^" + operand(e.args[1], 3);
      const int p = precedence(e);
      return operand(e.args[0], p) + " " + e.op + " " +
             operand(e.args[1], p + 1);
    }
  }
  return "";
}

std::string sexpr(const ast::Expr& e) {
  switch (e.kind) {
    case ast::ExprKind::kNumber:
      return number_text(e);
    case ast::ExprKind::kName:
      return e.text;
    case ast::ExprKind::kCall: {
      std::string out = "(call " + e.text;
      for (const ast::Expr& arg : e.args) out += " " + sexpr(arg);
      return out + ")";
    }
    case ast::ExprKind::kIndex:
      return "(index " + sexpr(e.args[0]) + " " + sexpr(e.args[1]) + ")";
    case ast::ExprKind::kMember:
      return "(. " + sexpr(e.args[0]) + " " + e.text + ")";
    case ast::ExprKind::kUnary:
      return std::string("(") + e.op + " " + sexpr(e.args[0]) + ")";
    case ast::ExprKind::kBinary:
      return std::string("(") + e.op + " " + sexpr(e.args[0]) + " " +
             sexpr(e.args[1]) + ")";
  }
  return "";
}

std::string format(const ast::File& file, const SourceManager& /*sources*/) {
  Emitter emit(file);
  bool previous_was_block = false;
  for (const ast::Item& item : file.items) {
    std::visit(
        overloaded{
            [&](const ast::Import& import) {
              emit.entry(0, import.range.begin,
                         "import " + quote(import.path.text), import.range.end,
                         previous_was_block);
              previous_was_block = false;
            },
            [&](const ast::UseRobot& use) {
              std::string text =
                  "use robot " + (use.robot_is_string ? quote(use.robot.text)
                                                      : use.robot.text);
              if (use.tip) text += " tip " + format_name(*use.tip);
              if (use.at) text += " at " + format_vector(*use.at);
              if (use.rpy) text += " rpy " + format_vector(*use.rpy);
              if (use.acceleration)
                text += " acceleration " + format_vector(*use.acceleration);
              emit.entry(0, use.range.begin, text, use.range.end,
                         previous_was_block);
              previous_was_block = false;
            },
            [&](const ast::SceneDecl& scene) {
              if (scene.from_file) {
                emit.entry(0, scene.range.begin,
                           "scene " + scene.name.text + " from " +
                               quote(scene.from_file->text),
                           scene.range.end, previous_was_block);
                previous_was_block = false;
                return;
              }
              emit.entry(0, scene.range.begin,
                         "scene " + scene.name.text + " {",
                         scene.name.range.end, true);
              emit.open_block();
              for (const ast::Shape& shape : scene.objects) {
                emit.entry(1, shape.range.begin, format_shape(shape),
                           shape.range.end);
              }
              const ast::SourceLoc close = closing_brace(scene.range);
              emit.flush_comments_before(1, close.offset);
              emit.entry(0, close, "}", scene.range.end);
              previous_was_block = true;
            },
            [&](const ast::RobotDecl& robot) {
              emit.entry(0, robot.range.begin,
                         "robot " + robot.name.text + " {",
                         robot.name.range.end, true);
              emit.open_block();
              for (const ast::RobotStmt& stmt : robot.body) {
                std::visit(
                    overloaded{
                        [&](const ast::RobotSetting& setting) {
                          std::string text = setting.key + " ";
                          if (setting.key == "dh") {
                            text += setting.word;
                          } else {
                            text += format_vector(*setting.vector);
                            if (setting.rpy)
                              text += " rpy " + format_vector(*setting.rpy);
                          }
                          emit.entry(1, setting.range.begin, text,
                                     setting.range.end);
                        },
                        [&](const ast::DhJoint& joint) {
                          std::string text =
                              std::string("joint ") +
                              (joint.prismatic ? "prismatic" : "revolute");
                          for (const ast::DhJoint::Param& param :
                               joint.params) {
                            text += " " + param.key + " " +
                                    format_quantity(param.value);
                          }
                          if (joint.properties.empty() &&
                              joint.collisions.empty()) {
                            emit.entry(1, joint.range.begin, text,
                                       joint.range.end);
                            return;
                          }
                          // The body's entries in source order: properties and
                          // shapes mixed.
                          struct Line {
                            ast::SourceRange range;
                            std::string text;
                          };
                          std::vector<Line> lines;
                          for (const auto& p : joint.properties) {
                            lines.push_back({p.range, format_link_property(p)});
                          }
                          for (const auto& s : joint.collisions)
                            lines.push_back({s.range, format_shape(s)});
                          std::sort(lines.begin(), lines.end(),
                                    [](const Line& a, const Line& b) {
                                      return a.range.begin.offset <
                                             b.range.begin.offset;
                                    });
                          ast::SourceLoc header_end =
                              joint.params.empty()
                                  ? joint.range.begin
                                  : joint.params.back().value.range.end;
                          emit.entry(1, joint.range.begin, text + " {",
                                     header_end);
                          emit.open_block();
                          for (const Line& line : lines) {
                            emit.entry(2, line.range.begin, line.text,
                                       line.range.end);
                          }
                          const ast::SourceLoc close =
                              closing_brace(joint.range);
                          emit.flush_comments_before(2, close.offset);
                          emit.entry(1, close, "}", joint.range.end);
                        },
                    },
                    stmt);
              }
              const ast::SourceLoc close = closing_brace(robot.range);
              emit.flush_comments_before(1, close.offset);
              emit.entry(0, close, "}", robot.range.end);
              previous_was_block = true;
            },
            [&](const ast::SequenceDecl& sequence) {
              emit.entry(0, sequence.range.begin,
                         "sequence " + sequence.name.text + " {",
                         sequence.name.range.end, true);
              emit.open_block();
              for (const ast::SequenceStmt& stmt : sequence.body) {
                const ast::SourceRange range = sequence_stmt_range(stmt);
                emit.entry(1, range.begin, format_sequence_stmt(stmt),
                           range.end);
              }
              const ast::SourceLoc close = closing_brace(sequence.range);
              emit.flush_comments_before(1, close.offset);
              emit.entry(0, close, "}", sequence.range.end);
              previous_was_block = true;
            },
            [&](const ast::TaskDecl& task) {
              emit.entry(0, task.range.begin, "task " + task.name.text + " {",
                         task.name.range.end, true);
              emit.open_block();
              for (const ast::TaskStmt& stmt : task.body) {
                const ast::SourceRange range = task_stmt_range(stmt);
                emit.entry(1, range.begin, format_task_stmt(stmt), range.end);
              }
              const ast::SourceLoc close = closing_brace(task.range);
              emit.flush_comments_before(1, close.offset);
              emit.entry(0, close, "}", task.range.end);
              previous_was_block = true;
            },
        },
        item);
  }
  emit.finish();
  return emit.take();
}

// ---- The AST dump ----

namespace {

std::string at(const ast::SourceRange& range) {
  return fmt::format("@{}:{}", range.begin.line, range.begin.column);
}

}  // namespace

std::string dump_ast(const ast::File& file, const SourceManager& sources) {
  std::string out = fmt::format(
      "File {}\n", file.file_id >= 0 && file.file_id < sources.size()
                       ? sources.file(file.file_id).name
                       : "<none>");
  auto line = [&](int depth, const std::string& text,
                  const ast::SourceRange& range) {
    out.append(depth * 2, ' ');
    out += text + " " + at(range) + "\n";
  };
  for (const ast::Item& item : file.items) {
    std::visit(
        overloaded{
            [&](const ast::Import& import) {
              line(1, "Import " + quote(import.path.text), import.range);
            },
            [&](const ast::UseRobot& use) {
              line(1,
                   "UseRobot " +
                       (use.robot_is_string ? quote(use.robot.text)
                                            : use.robot.text) +
                       (use.tip ? " tip=" + use.tip->text : "") +
                       (use.at ? " at=" + format_vector(*use.at) : "") +
                       (use.rpy ? " rpy=" + format_vector(*use.rpy) : "") +
                       (use.acceleration ? " acceleration=" +
                                               format_vector(*use.acceleration)
                                         : ""),
                   use.range);
            },
            [&](const ast::RobotDecl& robot) {
              line(1, "RobotDecl " + robot.name.text, robot.range);
              for (const ast::RobotStmt& stmt : robot.body) {
                std::visit(
                    overloaded{
                        [&](const ast::RobotSetting& s) {
                          std::string text = "RobotSetting " + s.key;
                          if (!s.word.empty()) text += " " + s.word;
                          if (s.vector) text += " " + format_vector(*s.vector);
                          if (s.rpy) text += " rpy=" + format_vector(*s.rpy);
                          line(2, text, s.range);
                        },
                        [&](const ast::DhJoint& j) {
                          std::string text =
                              std::string("DhJoint ") +
                              (j.prismatic ? "prismatic" : "revolute");
                          for (const auto& p : j.params)
                            text +=
                                " " + p.key + "=" + format_quantity(p.value);
                          line(2, text, j.range);
                          for (const auto& p : j.properties)
                            line(3, "LinkProperty " + format_link_property(p),
                                 p.range);
                          for (const auto& s : j.collisions)
                            line(3, "Collision " + format_shape(s), s.range);
                        },
                    },
                    stmt);
              }
            },
            [&](const ast::SceneDecl& scene) {
              line(
                  1,
                  "SceneDecl " + scene.name.text +
                      (scene.from_file ? " from=" + quote(scene.from_file->text)
                                       : ""),
                  scene.range);
              for (const ast::Shape& shape : scene.objects) {
                line(2, "Object " + format_shape(shape), shape.range);
              }
            },
            [&](const ast::SequenceDecl& sequence) {
              line(1, "SequenceDecl " + sequence.name.text, sequence.range);
              for (const ast::SequenceStmt& stmt : sequence.body) {
                line(2,
                     std::string(std::holds_alternative<ast::Step>(stmt)
                                     ? "Step "
                                     : "Expect ") +
                         format_sequence_stmt(stmt),
                     sequence_stmt_range(stmt));
              }
            },
            [&](const ast::TaskDecl& task) {
              line(1, "TaskDecl " + task.name.text, task.range);
              for (const ast::TaskStmt& stmt : task.body) {
                static const char* kNames[] = {
                    "SceneRef",  "Start",   "JointGoal",    "PointGoal",
                    "Orient",    "Follow",  "Avoid",        "LimitsBarrier",
                    "Potential", "Damping", "GravityMode",  "OnStall",
                    "OnLimit",   "Expect",  "PlantPayload", "PlantFeature"};
                static_assert(std::size(kNames) ==
                              std::variant_size_v<ast::TaskStmt>);
                std::string text = std::string(kNames[stmt.index()]) + " ";
                if (const auto* p = std::get_if<ast::Potential>(&stmt)) {
                  text += p->name.text + " = " + sexpr(p->body);
                } else {
                  text += format_task_stmt(stmt);
                }
                line(2, text, task_stmt_range(stmt));
              }
            },
        },
        item);
  }
  return out;
}

}  // namespace natmo::compiler
