// The HTML report: one self-contained page (the script and style bundled
// from report/web at build time and embedded in natmo, the data inline) that
// opens offline from file://. A run's page has its 3D replay, plots and
// summary (natmo run --out, natmo report); natmo test --report writes an
// index of every case with a replay per failed case, natmo bench --report
// the benchmark's plots per family.
#pragma once

#include <filesystem>
#include <istream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace natmo::cli {

// At most this many replay frames per run: a longer trajectory is
// decimated (every k-th row, and the last), so that a 30 s run's page stays
// well under 5 MB.
inline constexpr long kReportFrames = 3000;

// False when natmo was built without node/npm (report/CMakeLists.txt): no
// page can be written.
bool report_built_in();
// The message for that case, naming the fix.
std::string report_missing_message();
// Throws OutputError (exit 1) with that message when !report_built_in():
// `option` is what asked for a page ("--report"; empty for natmo report).
void require_report(std::string_view option);

// A run's data for the page, from trajectory.csv's text (`csv`; the rows of
// the columns it has, old and new headers alike), summary.json and
// scene.json (null when the folder has none). Notes say what was missing.
// Throws UsageError when the CSV has no header.
nlohmann::ordered_json run_report_data(const std::string& title,
                                       std::istream& csv,
                                       const nlohmann::ordered_json& summary,
                                       const nlohmann::ordered_json& scene,
                                       std::vector<std::string> notes);

// The same from a run folder: FOLDER/trajectory.csv must be there,
// summary.json and scene.json may be missing (an older run, a killed one).
// Throws UsageError naming the folder or file at fault.
nlohmann::ordered_json run_folder_report_data(
    const std::filesystem::path& folder);

// Writes the page of the run in FOLDER to FILE (OutputFile: OutputError
// when it cannot), returns its size in bytes.
std::size_t write_run_report(const std::filesystem::path& folder,
                             const std::filesystem::path& file);

// The whole page for `data` ("kind": run, test or bench). Throws
// std::logic_error when !report_built_in().
std::string report_page(const nlohmann::ordered_json& data);

}  // namespace natmo::cli
