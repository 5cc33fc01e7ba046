// rfb table track SPEC --out DIR
// rfb table track --eval ROW ENGINE EVAL.json [--eval ...] [--title T] --out DIR
//   the tracking table (bench/tables/tracking_table.h) from `rfb track eval` results listed in
//   SPEC, or given one by one (an --eval per row, engine and seed, rows in order of appearance):
//   DIR/tracking_table.json and DIR/tracking_table.md, the Markdown also printed.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/cli/commands.h"
#include "bench/tables/tracking_table.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::cli {
namespace {

struct TrackTableArgs {
  std::string spec, out, title;
  std::vector<std::string> evals;  // ROW ENGINE FILE triples
};

void RunTrackTable(const TrackTableArgs& args) {
  if (args.spec.empty() == args.evals.empty()) throw InputError("table track: give a SPEC file or --eval ROW ENGINE FILE entries (not both)");
  tables::TrackingTable table;
  if (!args.spec.empty()) {
    table = tables::LoadTrackingTableSpec(args.spec);
  } else {
    if (!args.title.empty()) table.title = args.title;
    for (size_t k = 0; k + 2 < args.evals.size(); k += 3) {
      const std::string &name = args.evals[k], &engine = args.evals[k + 1], &file = args.evals[k + 2];
      if (engine != "bullet" && engine != "mujoco") throw InputError("--eval " + name + " " + engine + ": expected the engine bullet or mujoco");
      auto row = std::find_if(table.rows.begin(), table.rows.end(), [&](const tables::TrackingTableRow& r) { return r.name == name; });
      if (row == table.rows.end()) row = table.rows.insert(table.rows.end(), tables::TrackingTableRow{name, {}});
      row->engines[engine].push_back(tables::LoadTrackingEval(file));
      table.sources.push_back(file);
    }
  }
  const std::string md = tables::TrackingTableMarkdown(table);
  std::filesystem::create_directories(args.out);
  WriteFileAtomically(args.out + "/tracking_table.json", tables::TrackingTableJson(table));
  WriteFileAtomically(args.out + "/tracking_table.md", md);
  std::printf("%s-> %s/tracking_table.json, tracking_table.md\n", md.c_str(), args.out.c_str());
}

void AddTableCommands(CLI::App& app) {
  auto* table = app.add_subcommand("table", "tables made from evaluation files");
  table->require_subcommand(1);
  static TrackTableArgs track;
  auto* t = table->add_subcommand("track", "the tracking table: rows of trackers, Bullet and MuJoCo columns, mean ± 95% CI over seeds");
  t->add_option("spec", track.spec, "TOML: title, [[row]] name, bullet = [eval.json per seed], mujoco = [...]")->check(CLI::ExistingFile);
  t->add_option("--eval", track.evals, "ROW ENGINE EVAL.json: one seed's evaluation of a row in bullet or mujoco (repeatable)")->expected(3)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  t->add_option("--title", track.title, "the table's title (with --eval)");
  t->add_option("--out", track.out, "output folder")->required();
  t->callback([] { RunTrackTable(track); });
}

const CommandRegistrar kRegisterTable("table", &AddTableCommands);

}  // namespace
}  // namespace rfb::cli
