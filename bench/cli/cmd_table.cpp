// rfb table track SPEC --out DIR
//   the tracking table (bench/tables/tracking_table.h) from `rfb track eval` results listed in
//   SPEC: DIR/tracking_table.json and DIR/tracking_table.md, the Markdown also printed.
#include <cstdio>
#include <filesystem>
#include <string>

#include "bench/cli/commands.h"
#include "bench/tables/tracking_table.h"
#include "sim/util/atomic_file.h"

namespace rfb::cli {
namespace {

struct TrackTableArgs {
  std::string spec, out;
};

void RunTrackTable(const TrackTableArgs& args) {
  const tables::TrackingTable table = tables::LoadTrackingTableSpec(args.spec);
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
  t->add_option("spec", track.spec, "TOML: title, [[row]] name, bullet = [eval.json per seed], mujoco = [...]")->required()->check(CLI::ExistingFile);
  t->add_option("--out", track.out, "output folder")->required();
  t->callback([] { RunTrackTable(track); });
}

const CommandRegistrar kRegisterTable("table", &AddTableCommands);

}  // namespace
}  // namespace rfb::cli
