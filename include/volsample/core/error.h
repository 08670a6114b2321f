// The one exception type volsample throws for bad input: its message is the
// one-line error the CLI prints ("scene.json: objects[2].radius: must be > 0").
#pragma once

#include <stdexcept>
#include <string>

namespace vs {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace vs
