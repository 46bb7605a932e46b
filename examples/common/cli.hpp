// examples/common/cli.hpp — the command-line conventions of roft's programs: a bad argument prints
// "PROGRAM: what was expected, got 'value'" and the usage text, and exits with status 2.
#pragma once

#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <iostream>
#include <string>
#include <type_traits>
#include <utility>

namespace roft::examples {

class Cli {
 public:
  Cli(std::string program, std::string usage) : program_(std::move(program)), usage_(std::move(usage)) {}

  [[noreturn]] void usage_error(const std::string& msg) const {
    std::cerr << program_ << ": " << msg << "\n\n" << usage_;
    std::exit(2);
  }

  /// `v` as a number in [lo, hi] (an integer if T is), or a usage error saying `what` was expected.
  template <class T>
  T number(const std::string& opt, const std::string& v, T lo, T hi, const char* what) const {
    try {
      std::size_t used = 0;
      const double x = std::stod(v, &used);
      if (used == v.size() && x >= static_cast<double>(lo) && x <= static_cast<double>(hi) &&
          (std::is_floating_point_v<T> || x == std::floor(x)))
        return static_cast<T>(x);
    } catch (const std::exception&) {
    }
    usage_error(opt + " expects " + what + ", got '" + v + "'");
  }

  /// An integer >= lo.
  int integer(const std::string& opt, const std::string& v, int lo) const {
    return number<int>(opt, v, lo, 1 << 30, ("an integer >= " + std::to_string(lo)).c_str());
  }

  /// The value named `v` among `names` ({{"point", A}, {"depth", B}}), or a usage error listing them
  /// ("--opt expects point or depth, got 'v'").
  template <class T>
  T choice(const std::string& opt, const std::string& v, std::initializer_list<std::pair<const char*, T>> names) const {
    std::string list;
    std::size_t i = 0;
    for (const auto& [name, value] : names) {
      if (v == name) return value;
      list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(name);
      ++i;
    }
    usage_error(opt + " expects " + list + ", got '" + v + "'");
  }

  /// The one argument loop of roft's programs: `--help` / `-h` prints the usage text to stdout and exits
  /// with status 0; every other argument `arg` goes to on_arg(arg, value), where value() takes the next
  /// argument as arg's value (a usage error "ARG needs a value" when there is none).
  template <class OnArg>
  void parse(int argc, char** argv, OnArg&& on_arg) const {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--help" || arg == "-h") {
        std::cout << usage_;
        std::exit(0);
      }
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) usage_error(arg + " needs a value");
        return argv[++i];
      };
      on_arg(arg, value);
    }
  }

  bool onoff(const std::string& opt, const std::string& v) const {
    if (v == "on") return true;
    if (v == "off") return false;
    usage_error(opt + " expects on or off, got '" + v + "'");
  }

 private:
  std::string program_, usage_;
};

}  // namespace roft::examples
