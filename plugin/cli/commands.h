// One registration function per subcommand (one file each).
#pragma once

#include <CLI/CLI.hpp>

namespace caustic::cli {

void addRenderCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addDesignCommand(CLI::App& app);
void addBatchCommand(CLI::App& app);
void addExportCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addToleranceCommand(CLI::App& app);

}  // namespace caustic::cli
