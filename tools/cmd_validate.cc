// hanimcap validate [--table annex|corrected] [--json]: the annex consistency checks.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "hanim/validate.h"
#include "tools/commands.h"

namespace hanimcap::cli {

void AddValidateCommand(CLI::App& app) {
  struct Args {
    std::string table = "annex";
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "Check the H-Anim annex tables for mirror mismatches, sides and finger order (finds the errata)");
  cmd->add_option("--table", args->table, "Which values to check")
      ->check(CLI::IsMember({"annex", "corrected"}))
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "One JSON object per issue instead of text");
  cmd->callback([args] {
    hanim::Table table;
    hanim::ParseTable(args->table, &table);
    const auto issues = hanim::ValidateTables(table);
    for (const auto& issue : issues) {
      if (args->json) {
        const nlohmann::json j = {{"kind", hanim::IssueKindName(issue.kind)},
                                  {"loa", issue.loa},
                                  {"names", issue.names},
                                  {"magnitude_m", issue.magnitude},
                                  {"message", issue.message}};
        std::printf("%s\n", j.dump().c_str());
      } else {
        std::printf("LOA %d  %-6s  %s\n", issue.loa, hanim::IssueKindName(issue.kind), issue.message.c_str());
      }
    }
    if (!args->json) std::printf("%zu issue(s) in the %s tables\n", issues.size(), hanim::TableName(table));
  });
}

}  // namespace hanimcap::cli
