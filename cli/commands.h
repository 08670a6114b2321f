// The subcommands, one file each: each adds itself to the CLI11 app and
// returns the function that runs it once parsed (cli/main.cpp dispatches).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace vs_cli {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// volsample voxelize SCENE.json|MESH -o OUT [...] (cli/voxelize_command.cpp)
Subcommand addVoxelizeCommand(CLI::App& app);
/// volsample info FILE: dims, spacing, origin, stored type, values (cli/info_command.cpp)
Subcommand addInfoCommand(CLI::App& app);
/// volsample slice VOLUME... -o SLICE.png [...] (cli/slice_command.cpp)
Subcommand addSliceCommand(CLI::App& app);
/// volsample tables [--filter K]: the Eq. 1 tables' sizes and errors (cli/tables_command.cpp)
Subcommand addTablesCommand(CLI::App& app);
/// volsample molecule ATOMS.xyz -o OUT.nrrd: a simulated electron density (the dataset of Fig. 7)
Subcommand addMoleculeCommand(CLI::App& app);
/// volsample render SCENE.json -o IMAGE.png [...] (cli/render_command.cpp)
Subcommand addRenderCommand(CLI::App& app);
/// volsample accuracy [...]: the intersection and normal accuracy study (Figs. 9, 10)
Subcommand addAccuracyCommand(CLI::App& app);

}  // namespace vs_cli
