#include "natmo/compiler/driver.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>

#include "natmo/compiler/analysis.hpp"
#include "natmo/compiler/formatter.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/overloaded.hpp"
#include "natmo/compiler/parser.hpp"
#include "natmo/compiler/scene_yaml.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/ir/read_file.hpp"
#include "natmo/model/robots.hpp"

namespace natmo::compiler {

namespace {

// The longest chain of imports (a file importing one that imports ...).
constexpr std::size_t kMaxImportDepth = 64;

// Parses file `id` and the files it imports, depth first. `active` holds the
// files on the current import path (a cycle) and `loaded` every file seen.
void parse_with_imports(Compilation& c, int id,
                        std::vector<std::string>& active,
                        std::set<std::string>& loaded) {
  const std::size_t first_diagnostic = c.diags.diagnostics().size();
  c.files.push_back(parse(c.sources, id, c.diags));
  // Lines of this file with an error: an import there is not followed (its
  // path may be the broken part).
  std::set<int> error_lines;
  for (std::size_t i = first_diagnostic; i < c.diags.diagnostics().size();
       ++i) {
    const Diagnostic& d = c.diags.diagnostics()[i];
    if (d.range.begin.file == id) error_lines.insert(d.range.begin.line);
  }
  // Copy the imports: parsing more files grows c.files.
  std::vector<ast::Import> imports;
  for (const ast::Item& item : c.files.back().items) {
    const auto* import = std::get_if<ast::Import>(&item);
    if (import && !error_lines.count(import->range.begin.line)) {
      imports.push_back(*import);
    }
  }
  const std::filesystem::path dir =
      std::filesystem::path(c.sources.file(id).name).parent_path();
  for (const ast::Import& import : imports) {
    std::filesystem::path path(import.path.text);
    if (path.is_relative()) path = dir / path;
    const std::string name = path.lexically_normal().string();
    std::error_code error;
    std::string key = std::filesystem::weakly_canonical(path, error).string();
    if (error) key = name;
    // Messages name the file as the import wrote it: the resolved path
    // depends on the folder natmo runs in, and the message's location
    // already names the importing file.
    const std::string& written = import.path.text;
    if (std::find(active.begin(), active.end(), key) != active.end()) {
      c.diags.report(DiagnosticKind::kImportCycle, import.path.range, written);
      continue;
    }
    if (loaded.count(key)) continue;  // imported twice: once is enough
    // Each level is a recursion of this function: bounded, like the
    // parser's nesting.
    if (active.size() >= kMaxImportDepth) {
      c.diags.report(DiagnosticKind::kImportTooDeep, import.path.range, written,
                     kMaxImportDepth);
      continue;
    }
    std::string text, why;
    if (!std::filesystem::exists(path, error)) {
      c.diags.report(DiagnosticKind::kImportNotFound, import.path.range,
                     written);
      continue;
    }
    if (!read_regular_file(name, &text, &why)) {
      c.diags.report(DiagnosticKind::kCannotOpenFile, import.path.range,
                     written, why);
      continue;
    }
    loaded.insert(key);
    active.push_back(key);
    parse_with_imports(c, c.sources.add(name, std::move(text)), active, loaded);
    active.pop_back();
  }
}

std::unique_ptr<Compilation> load(const std::string& name, std::string text) {
  auto c = std::make_unique<Compilation>();
  const int id = c->sources.add(name, std::move(text));
  std::error_code error;
  std::string key = std::filesystem::weakly_canonical(name, error).string();
  if (error) key = name;
  std::vector<std::string> active = {key};
  std::set<std::string> loaded = {key};
  parse_with_imports(*c, id, active, loaded);
  return c;
}

}  // namespace

// ---- Resolve: the robot and the scene files, loaded before the checks ----

namespace {

// `path` as written in the file of `range`: a relative path starts from
// that file's folder.
std::string relative_to(const Compilation& c, const ast::SourceRange& range,
                        const std::string& path) {
  if (std::filesystem::path(path).is_absolute()) return path;
  if (range.begin.file < 0) return path;
  const std::string dir =
      std::filesystem::path(c.sources.file(range.begin.file).name)
          .parent_path()
          .string();
  if (dir.empty()) return path;
  return (std::filesystem::path(dir) / path).lexically_normal().string();
}

// Built-in robots by (name, tip), each built once per process: building one
// parses its embedded URDF, which took about as long as checking a
// 1,000-line task file. Models are immutable once built.
std::shared_ptr<const ArmModel> cached_builtin_robot(const std::string& name,
                                                     const std::string& tip) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::string>,
                  std::shared_ptr<const ArmModel>>
      cache;
  const std::lock_guard<std::mutex> lock(mutex);
  std::shared_ptr<const ArmModel>& model = cache[{name, tip}];
  if (!model)
    model = std::make_shared<const ArmModel>(builtin_robot(name, tip));
  return model;
}

// Loads the robot of `use` with `make(tip)`: first without the tip, then,
// when the model has that frame, with it (the checks report a wrong tip).
template <class Make>
Compilation::LoadedRobot load_robot(const ast::UseRobot& use, Make make) {
  Compilation::LoadedRobot loaded;
  try {
    loaded.arm = make("");
  } catch (const ModelError& e) {
    loaded.error = e.what();
    return loaded;
  }
  if (!use.tip || !loaded.arm->find_frame(use.tip->text)) return loaded;
  try {
    loaded.arm_at_tip = make(use.tip->text);
  } catch (const ModelError& e) {
    loaded.tip_error = e.what();
  }
  return loaded;
}

// The robot `use` names, unless it is a `robot` block or an unknown name.
std::optional<Compilation::LoadedRobot> resolve_robot(
    const Compilation& c, const ast::UseRobot& use) {
  const std::string& name = use.robot.text;
  for (const ast::File& file : c.files) {
    for (const ast::Item& item : file.items) {
      const auto* decl = std::get_if<ast::RobotDecl>(&item);
      if (decl && !use.robot_is_string && decl->name.text == name) {
        return std::nullopt;
      }
    }
  }
  const bool is_path = use.robot_is_string ||
                       name.find('/') != std::string::npos ||
                       name.ends_with(".urdf");
  if (is_path) {
    const std::string source = relative_to(c, use.robot.range, name);
    // Read here, so that messages name the file as written: the resolved
    // path depends on the folder natmo runs in.
    std::string urdf, why;
    if (!read_regular_file(source, &urdf, &why)) {
      Compilation::LoadedRobot loaded;
      loaded.source = source;
      std::error_code missing;
      loaded.error =
          std::filesystem::exists(source, missing)
              ? fmt::format("cannot read the file: {}", why)
              : "there is no such file or it cannot be read (a relative path starts from the task file's folder)";
      return loaded;
    }
    Compilation::LoadedRobot loaded =
        load_robot(use, [&](const std::string& tip) {
          return std::make_shared<const ArmModel>(load_urdf_string(
              urdf, name, "", tip,
              std::filesystem::path(source).parent_path().string()));
        });
    loaded.source = source;
    return loaded;
  }
  if (!is_builtin_robot(name)) return std::nullopt;
  Compilation::LoadedRobot loaded = load_robot(
      use,
      [&](const std::string& tip) { return cached_builtin_robot(name, tip); });
  loaded.source = name;
  return loaded;
}

}  // namespace

void resolve_inputs(Compilation& c) {
  for (ast::File& file : c.files) {
    for (ast::Item& item : file.items) {
      if (auto* use = std::get_if<ast::UseRobot>(&item)) {
        if (!c.use_robot) c.use_robot = use;
      } else if (auto* scene = std::get_if<ast::SceneDecl>(&item)) {
        if (!scene->from_file) continue;
        const std::string path =
            relative_to(c, scene->from_file->range, scene->from_file->text);
        SceneYamlResult read = read_scene_yaml(path, scene->from_file->range);
        scene->objects = std::move(read.objects);
        read.objects.clear();
        c.scene_files[scene] = std::move(read);
      }
    }
  }
  if (c.use_robot) c.loaded_robot = resolve_robot(c, *c.use_robot);
  c.inputs_resolved = true;
}

void resolve_and_check(Compilation& c) {
  resolve_inputs(c);
  check(c);
}

void check_if_parsed(Compilation& c) {
  if (!c.files.empty() && !c.diags.has_errors()) resolve_and_check(c);
}

std::unique_ptr<Compilation> load_file(const std::string& path) {
  std::string text, error;
  if (!read_regular_file(path, &text, &error)) {
    auto c = std::make_unique<Compilation>();
    c->diags.report(DiagnosticKind::kCannotOpenFile, ast::SourceRange{}, path,
                    error);
    return c;
  }
  return load(path, std::move(text));
}

std::unique_ptr<Compilation> load_string(const std::string& name,
                                         const std::string& text) {
  return load(name, text);
}

int run_check(const std::vector<std::string>& paths,
              const CheckOptions& options, std::ostream& out,
              std::ostream& err) {
  bool failed = false;
  for (const std::string& path : paths) {
    std::unique_ptr<Compilation> c = load_file(path);
    check_if_parsed(*c);
    err << c->diags.render();
    failed = failed || c->diags.has_errors();
    if (options.explain && !c->diags.has_errors() && explain_hook()) {
      const std::string text = explain_hook()(*c);
      out << text;
      if (!text.empty() && text.back() != '\n') out << '\n';
    }
  }
  return failed ? 2 : 0;
}

ExplainHook& explain_hook() {
  static ExplainHook hook = [](const Compilation& c) { return explain(c); };
  return hook;
}

namespace {

int compile_loaded(Compilation& c, const CompileOptions& options,
                   std::ostream& out, std::ostream& err) {
  if (options.dump_after == "parse") {
    err << c.diags.render();
    if (c.diags.has_errors()) return 2;
    for (const ast::File& file : c.files) out << dump_ast(file, c.sources);
    return 0;
  }
  check_if_parsed(c);
  err << c.diags.render();
  if (c.diags.has_errors()) return 2;
  if (options.dump_after == "check") {
    for (const ast::File& file : c.files) out << dump_ast(file, c.sources);
    return 0;
  }
  if (!options.task.empty() && !c.find_task(options.task)) {
    const std::vector<std::string> names = c.task_names();
    std::string list;
    for (const std::string& name : names)
      list += (list.empty() ? "" : ", ") + name;
    const std::string near = closest_match(options.task, names);
    err << "natmo: error: no task '" << options.task << "' in "
        << c.sources.file(0).name
        << (near.empty() ? "" : " (did you mean '" + near + "'?)")
        << "; tasks: " << (list.empty() ? "none" : list) << "\n";
    return 2;
  }
  try {
    if (!options.dump_after.empty()) {
      out << dump_after(c, options.dump_after, options.task);
      return 0;
    }
    LowerOptions lower_options;
    lower_options.task = options.task;
    const ir::Program program = lower(c, lower_options);
    if (options.emit == "json") {
      out << ir::to_json(program) << "\n";
    } else {
      out << ir::to_text(program);
    }
  } catch (const LowerError& e) {
    err << "natmo: error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}

}  // namespace

int run_compile(const CompileOptions& options, std::ostream& out,
                std::ostream& err) {
  std::unique_ptr<Compilation> c = load_file(options.path);
  return compile_loaded(*c, options, out, err);
}

int compile_text(const std::string& name, const std::string& text,
                 const CompileOptions& options, std::ostream& out,
                 std::ostream& err) {
  std::unique_ptr<Compilation> c = load_string(name, text);
  return compile_loaded(*c, options, out, err);
}

int run_fmt(const std::string& path, bool check_only, bool in_place,
            std::ostream& out, std::ostream& err) {
  std::string text, error;
  Compilation c;
  if (!read_regular_file(path, &text, &error)) {
    c.diags.report(DiagnosticKind::kCannotOpenFile, ast::SourceRange{}, path,
                   error);
    err << c.diags.render();
    return 2;
  }
  const int id = c.sources.add(path, text);
  const ast::File file = parse(c.sources, id, c.diags);
  if (c.diags.has_errors()) {
    err << c.diags.render();
    return 2;
  }
  const std::string formatted = format(file, c.sources);
  if (check_only) {
    if (formatted == text) return 0;
    err << path << ": not formatted; run `natmo fmt " << path << "`\n";
    return 1;
  }
  if (in_place) {
    if (formatted != text) {
      std::ofstream file_out(path, std::ios::binary | std::ios::trunc);
      file_out << formatted;
      if (!file_out) {
        err << "natmo: error: cannot write '" << path << "'\n";
        return 2;
      }
    }
    return 0;
  }
  out << formatted;
  return 0;
}

}  // namespace natmo::compiler
