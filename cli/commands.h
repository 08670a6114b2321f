// Subcommands defined outside main.cpp: each adds itself to the CLI11 app and
// returns the function that runs it once parsed.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace vs_cli {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// volsample render SCENE.json -o IMAGE.png [...] (cli/render_command.cpp)
Subcommand addRenderCommand(CLI::App& app);
/// volsample accuracy [...]: the intersection and normal accuracy study (Figs. 9, 10)
Subcommand addAccuracyCommand(CLI::App& app);
/// volsample molecule ATOMS.xyz -o OUT.nrrd: a simulated electron density (the dataset of Fig. 7)
Subcommand addMoleculeCommand(CLI::App& app);

}  // namespace vs_cli
