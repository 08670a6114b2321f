// volsample info FILE: what a volume file holds (io/info.h).
#include <cstdio>
#include <memory>
#include <string>

#include "choices.h"
#include "commands.h"
#include "volsample/io/info.h"
#include "volsample/io/volume_formats.h"

namespace vs_cli {

Subcommand addInfoCommand(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* info = app.add_subcommand(
      "info", "Describe a volume: dims, spacing, origin, stored sample type, values");
  info->add_option("file", *path, "Volume file (" + extensionList(VolumeFiles::Readable) + ")")
      ->required();
  return {info, [path] {
            const vs::Volume v = vs::readVolume(*path);
            std::fputs(vs::describeVolume(v).c_str(), stdout);
            return 0;
          }};
}

}  // namespace vs_cli
