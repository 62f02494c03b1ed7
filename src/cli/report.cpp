// pickahead report: one self-contained HTML page over the experiments' --out folders.

#include <cstdio>
#include <memory>

#include "command.hpp"
#include "pickahead/core/provenance.hpp"
#include "pickahead/report/report.hpp"

namespace pickahead::cli {

namespace {

struct ReportOptions {
  std::string in, out = "report";
  std::string title = ReportContext{}.title;
};

int report_command(const ReportOptions& o) {
  const std::vector<ExperimentOutput> outputs = read_experiment_outputs(o.in);
  ReportContext context;
  context.title = o.title;
  context.provenance = provenance();
  const auto file = write_report(outputs, context, o.out);
  std::printf("%zu experiments from %s:", outputs.size(), o.in.c_str());
  for (const ExperimentOutput& output : outputs) std::printf(" %s", output.name.c_str());
  std::printf("\nwrote %s (open it in a browser; it needs no network)\n", file.string().c_str());
  return 0;
}

}  // namespace

void add_report_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<ReportOptions>();
  auto* cmd = app.add_subcommand("report", "one static HTML page (tables, plots, pictures) over experiment folders");
  cmd->add_option("--in", o->in, "folder with the experiments' --out folders (each with result.json)")
      ->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out, "folder for index.html")->capture_default_str();
  cmd->add_option("--title", o->title, "the page's title")->capture_default_str();
  commands.push_back({cmd, [o](const Invocation&) { return report_command(*o); }});
}

}  // namespace pickahead::cli
