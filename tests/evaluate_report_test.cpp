#include "accelid/formats/scenario_toml.hpp"
#include "accelid/evaluate/report.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "accelid/evaluate/figures.hpp"
#include "accelid/io/csv_writer.hpp"
#include "test_util.hpp"

namespace accelid {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("accelid-report-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// A small evaluation with two methods and a two-point sweep, shared by the tests below.
struct Fixture {
  EvaluationReport report;
  Fixture() {
    Scenario s;
    s.dt = 0.5;
    s.duration = 150.0;
    s.alpha_p_step = 1.0;
    MonteCarloOptions o;
    o.runs = 2;
    o.base_seed = 5;
    const std::vector<Method> methods{Method::kKalman, Method::kLsq};
    report.settings = {.command = "evaluate",
                       .scenario_source = "default",
                       .seed = 5,
                       .runs = 2,
                       .threads = 0,
                       .assignments = {"dt=0.5", "duration=150"}};
    report.evaluations.push_back(run_monte_carlo(MethodFactory(s, methods), o));
    report.sweep = run_sweep({s, MethodOptions{}}, methods, parse_sweep("omega0_error=-0.01:0.01:2"), o);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TEST(EvaluateReport, EveryScenarioKeyIsReportedWithItsValue) {
  // Give every numeric key a distinct value through set_scenario_key and read it back from the report.
  Scenario s;
  const auto& keys = Scenario::keys();
  double value = 0.25;
  for (const auto& key : keys) {
    if (Scenario::is_text_key(key)) continue;
    set_scenario_key(s, key, format_number(value));
    value += 1.0;
  }
  set_scenario_key(s, "name", "probe");
  const std::vector<ScenarioSetting> settings = scenario_settings(s);
  ASSERT_EQ(settings.size(), keys.size()) << "a scenario key is missing from report.cpp's table";
  value = 0.25;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    EXPECT_EQ(settings[k].key, keys[k]);
    if (keys[k] == "name") {
      EXPECT_EQ(settings[k].text, "probe");
    } else if (Scenario::is_text_key(keys[k])) {
      EXPECT_FALSE(settings[k].text.empty());
    } else {
      EXPECT_EQ(settings[k].number, value) << keys[k];
      value += 1.0;
    }
  }
}

TEST(EvaluateReport, MetricsAreFormattedWithThreeSignificantDigits) {
  EXPECT_EQ(format_metric(0.028284), "0.0283");
  EXPECT_EQ(format_metric(114.2), "114");
  EXPECT_EQ(format_metric(-1.5), "-1.50");
  EXPECT_EQ(format_metric(1.234e-5), "1.23e-05");
  EXPECT_EQ(format_metric(kNaN), "-");
  EXPECT_EQ(format_metric(0.0), "0");
  const std::string bar = format_progress(5, 20, 2.0);
  EXPECT_NE(bar.find("5/20 runs"), std::string::npos) << bar;
  EXPECT_NE(bar.find("2.5 runs/s"), std::string::npos) << bar;
  EXPECT_NE(bar.find("6 s left"), std::string::npos) << bar;
}

TEST(EvaluateReport, MarkdownTablesHaveAHeaderAndOneRowPerMethod) {
  const EvaluationReport& report = fixture().report;
  const MonteCarloResult& r = report.evaluations.front();
  const std::vector<std::string> table = lines_of(markdown_table(r));
  ASSERT_EQ(table.size(), 2u + r.methods.size());
  EXPECT_EQ(table[0].rfind("| method | alpha_P bias (arcsec) | RMSE (arcsec) |", 0), 0u) << table[0];
  EXPECT_EQ(table[1].rfind("|---|", 0), 0u);
  const auto columns = [](const std::string& line) { return std::count(line.begin(), line.end(), '|'); };
  for (std::size_t k = 0; k < table.size(); ++k) EXPECT_EQ(columns(table[k]), columns(table[0])) << table[k];
  EXPECT_EQ(table[2].rfind("| kalman | ", 0), 0u);
  EXPECT_NE(table[3].find(format_metric(r.methods[1].alpha_p.rmse())), std::string::npos);
  const std::vector<std::string> sweep = lines_of(markdown_sweep_table(*report.sweep));
  EXPECT_EQ(sweep.size(), 2u + 2u * 2u);  // 2 values x 2 methods
  const std::string comparison = markdown_comparison(report.evaluations);
  EXPECT_NE(comparison.find("default RMSE (arcsec)"), std::string::npos);
  const std::string v = verdict(report.evaluations);
  EXPECT_EQ(v.rfind("Verdict: on default ", 0), 0u) << v;
  const std::string full = markdown_report(report);
  EXPECT_NE(full.find("# accelid evaluate report"), std::string::npos);
  EXPECT_NE(full.find("seed 5"), std::string::npos);
}

TEST(EvaluateReport, JsonParsesAndHoldsEveryNumberAndTheSettings) {
  const EvaluationReport& report = fixture().report;
  const nlohmann::json j = nlohmann::json::parse(report_json(report));
  EXPECT_EQ(j.at("accelid_version"), ACCELID_VERSION);
  EXPECT_EQ(j.at("settings").at("seed"), 5);
  EXPECT_EQ(j.at("settings").at("set").size(), 2u);
  const auto& evaluation = j.at("evaluations").at(0);
  for (const auto& key : Scenario::keys()) EXPECT_TRUE(evaluation.at("scenario").contains(key)) << key;
  const MonteCarloResult& r = report.evaluations.front();
  EXPECT_EQ(evaluation.at("crlb").at("known_parameters").get<double>(), r.crlb.known);
  const auto& methods = evaluation.at("methods");
  ASSERT_EQ(methods.size(), r.methods.size());
  for (std::size_t k = 0; k < r.methods.size(); ++k) {
    EXPECT_EQ(methods[k].at("method"), std::string(to_string(r.methods[k].method)));
    // Round trip: nlohmann writes the shortest representation that reads back exactly.
    EXPECT_EQ(methods[k].at("alpha_p").at("rmse").get<double>(), r.methods[k].alpha_p.rmse());
    EXPECT_EQ(methods[k].at("alpha_p").at("count").get<std::int64_t>(), r.methods[k].alpha_p.count);
  }
  // Both methods report a mean NIS (LSQ: of its one-step prediction error, sliding_lsq.hpp).
  EXPECT_TRUE(methods[1].at("mean_nis").is_number());
  EXPECT_EQ(j.at("sweep").at("points").size(), 2u);
  EXPECT_EQ(j.at("sweep").at("key"), "omega0_error");
}

TEST(EvaluateReport, FilesExistAndAreWellFormed) {
  const EvaluationReport& report = fixture().report;
  const MonteCarloResult& r = report.evaluations.front();
  const fs::path dir = fresh_dir("files");
  const FigureResult figures = write_evaluation_figures(dir, "", r);
  const FigureResult sweep = write_sweep_figures(dir, "", *report.sweep);
  // The curves CSV: header, then one row per sample with the same number of cells.
  const std::vector<std::string> curves = lines_of(read_text(dir / "curves.csv"));
  ASSERT_EQ(curves.size(), 1u + r.t.size());
  EXPECT_EQ(curves[0],
            "t,alpha,alpha_p_true,kalman_alpha_p,kalman_error,kalman_rmse,kalman_bias,lsq_alpha_p,lsq_error,"
            "lsq_rmse,"
            "lsq_bias");
  const auto cells = [](const std::string& line) { return std::count(line.begin(), line.end(), ',') + 1; };
  for (const auto& line : curves) ASSERT_EQ(cells(line), 11) << line;
  const std::vector<std::string> sweep_rows = lines_of(read_text(dir / "sweep.csv"));
  ASSERT_EQ(sweep_rows.size(), 3u);
  EXPECT_EQ(sweep_rows[0].rfind("value,axis,crlb_known,crlb_unknown,kalman_bias,", 0), 0u) << sweep_rows[0];
  EXPECT_EQ(sweep_rows[1].rfind("-0.01,-1,", 0), 0u) << sweep_rows[1];
  EXPECT_TRUE(fs::exists(dir / "figures.gp"));
  EXPECT_TRUE(fs::exists(dir / "sweep.gp"));
  if (!program_available("gnuplot")) {
    GTEST_SKIP() << "gnuplot is not installed: the figure files cannot be checked (" << figures.message
                 << ")";
  }
  EXPECT_TRUE(figures.rendered) << figures.message;
  EXPECT_TRUE(sweep.rendered) << sweep.message;
  EXPECT_EQ(figures.figures.size(), 6u);  // signal, error, rmse x png, svg
  for (const auto& name : figures.figures) {
    const std::string content = read_text(dir / name);
    if (name.ends_with(".png")) EXPECT_EQ(content.substr(0, 4), "\x89PNG") << name;
    if (name.ends_with(".svg")) EXPECT_NE(content.find("<svg"), std::string::npos) << name;
  }
  // Axis labels carry units.
  const std::string svg = read_text(dir / "sweep.svg");
  EXPECT_NE(svg.find("assumed w0 error (%)"), std::string::npos);
  EXPECT_NE(svg.find("alpha_P RMSE (arcsec)"), std::string::npos);
}

TEST(EvaluateReport, MissingGnuplotIsReportedAndTheDataAreStillWritten) {
  const MonteCarloResult& r = fixture().report.evaluations.front();
  const fs::path dir = fresh_dir("no-gnuplot");
  FigureOptions options;
  options.gnuplot = "/nonexistent/gnuplot";
  const FigureResult figures = write_evaluation_figures(dir, "x_", r, options);
  EXPECT_FALSE(figures.rendered);
  EXPECT_TRUE(figures.figures.empty());
  EXPECT_NE(figures.message.find("not found"), std::string::npos) << figures.message;
  EXPECT_TRUE(fs::exists(dir / "x_curves.csv"));
  EXPECT_TRUE(fs::exists(dir / "x_figures.gp"));
  EXPECT_EQ(figures.data_files, (std::vector<std::string>{"x_curves.csv", "x_figures.gp"}));
}

TEST(EvaluateReport, UnwritablePathsAreNamed) {
  try {
    write_text_file("/nonexistent-dir/report.md", "x");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/report.md"), std::string::npos);
  }
}

}  // namespace
}  // namespace accelid
