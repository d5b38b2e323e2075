// natmo report DIR: (re)writes DIR/report.html, the self-contained page of
// the run natmo run --out DIR wrote (report_html.hpp), from the files in the
// folder; an older natmo's folder (no scene.json, bare column names) still
// gives the plots. Exit 0 when written, 1 when natmo was built without the
// report or the page could not be written, 2 on a folder that is no run.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "output_file.hpp"
#include "report_html.hpp"

namespace natmo::cli {
namespace {

struct ReportOptions {
  std::string folder;
  std::string output;  // empty: FOLDER/report.html
  bool quiet = false;
};

int write_report(const ReportOptions& options) {
  require_report("");
  const std::filesystem::path file =
      options.output.empty()
          ? std::filesystem::path(options.folder) / "report.html"
          : std::filesystem::path(options.output);
  const std::size_t bytes = write_run_report(options.folder, file);
  if (!options.quiet) {
    std::cout << fmt::format("wrote {} ({:.2f} MB); open it in a browser\n",
                             file.string(), bytes / 1e6);
  }
  return kExitOk;
}

}  // namespace

Command add_report_command(CLI::App& natmo) {
  auto options = std::make_shared<ReportOptions>();
  CLI::App* app = natmo.add_subcommand(
      "report",
      "Write the HTML report (3D replay, plots, summary) of a natmo run --out folder.");
  app->add_option("DIR", options->folder,
                  "The run's folder (trajectory.csv, summary.json, scene.json)")
      ->required();
  app->add_option("--output", options->output,
                  "Write the page here instead of DIR/report.html");
  app->add_flag("--quiet", options->quiet, "Print nothing on success");
  return {app, [options] { return write_report(*options); }};
}

}  // namespace natmo::cli
