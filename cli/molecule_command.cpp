// `volsample molecule`: the simulated dataset of Figure 7 (sampled/molecule.h).
#include <memory>
#include <string>

#include "choices.h"
#include "commands.h"
#include "volsample/io/volume_formats.h"
#include "volsample/sampled/molecule.h"

namespace vs_cli {

Subcommand addMoleculeCommand(CLI::App& app) {
  struct Args {
    std::string input, output, encoding = "gzip", compression;
    vs::MoleculeOptions options;
  };
  auto a = std::make_shared<Args>();
  auto* sub = app.add_subcommand(
      "molecule", "Simulate a molecule's electron density (Gaussian atoms) from an XYZ file");
  sub->add_option("atoms", a->input,
                  "Atom positions (.xyz: count, comment, 'El x y z' lines, angstroms)")
      ->required();
  sub->add_option("-o,--output", a->output,
                  "Output volume, format by extension (" + extensionList(VolumeFiles::Writable) +
                      "); float32, world units angstroms")
      ->required();
  sub->add_option("--spacing", a->options.spacing, "Grid spacing in angstroms. Default: 0.2")
      ->check(CLI::PositiveNumber);
  sub->add_option("--margin", a->options.margin, "Margin around the atoms, angstroms. Default: 3")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--sigma-scale", a->options.sigmaScale,
                  "Gaussian sigma per van der Waals radius. Default: 1/3")
      ->check(CLI::PositiveNumber);
  sub->add_option("--threads", a->options.threads, "Worker threads; 0 = all cores. Default: 0")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--encoding", a->encoding,
                  "NRRD encoding (.nrrd output only): gzip or raw. Default: gzip")
      ->check(CLI::IsMember({"gzip", "raw"}));
  addCompressionOption(*sub, a->compression);
  Subcommand out;
  out.app = sub;
  out.run = [a] {
    vs::outputFormat(a->output);  // a bad extension fails before the simulation
    const vs::Volume v = vs::moleculeDensity(vs::readXyz(a->input), a->options);
    vs::VolumeWriteOptions write;
    write.format["encoding"] = a->encoding;
    if (!a->compression.empty()) write.format["compression"] = a->compression;
    vs::writeVolume(v, a->output, write);
    return 0;
  };
  return out;
}

}  // namespace vs_cli
