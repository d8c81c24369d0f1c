#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

/// The command-line conventions every cfk program keeps (one place, header-only):
///   --help or -h anywhere   the usage on stdout, exit 0
///   --version anywhere      "PROGRAM VERSION" on stdout, exit 0
///   a usage error           (a missing positional argument, an option where a positional one
///                           belongs, an unknown option, a bad option value) the reason and the
///                           usage on stderr, exit 2
///   an input error          (a file that cannot be read or is malformed) the program's own
///                           message on stderr, exit 1
/// CFK_VERSION is the CMake project's version (the cfk_cli target defines it).

namespace cfk::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInputError = 1;
inline constexpr int kExitUsageError = 2;

/// The reason and the usage on stderr; returns kExitUsageError for main to return.
inline int usage_error(const char* program, const char* usage, const std::string& why) {
  std::fprintf(stderr, "%s: %s\n%s", program, why.c_str(), usage);
  return kExitUsageError;
}

/// An option the program does not know.
inline int unknown_option(const char* program, const char* usage, const std::string& option) {
  return usage_error(program, usage, "unknown option '" + option + "'");
}

/// --help and --version, and the first `positional` arguments present and not options. Returns
/// -1 when main should go on, otherwise the exit code main returns.
inline int standard_options(int argc, char** argv, const char* program, const char* usage, int positional = 0) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::fputs(usage, stdout);
      return kExitOk;
    }
    if (std::strcmp(argv[i], "--version") == 0) {
      std::printf("%s %s\n", program, CFK_VERSION);
      return kExitOk;
    }
  }
  for (int i = 1; i <= positional; ++i) {
    if (i >= argc) return usage_error(program, usage, "missing argument");
    if (argv[i][0] == '-' && argv[i][1] != '\0') return unknown_option(program, usage, argv[i]);
  }
  return -1;
}

/// The options after a program's positional arguments, each bound to the variable it sets:
///   cli::Options o(argc, argv, 2, kProgram, kUsage);
///   o.text("--iface", iface).number("--rate", rate).integer("--robot", robot).flag("--quiet", quiet)
///    .texts("--arm", arms);  // repeatable
///   if (const int rc = o.parse(); rc >= 0) return rc;
/// An unknown option, a missing value or a value that is not a (finite) number is a usage error.
class Options {
 public:
  Options(int argc, char** argv, int first, const char* program, const char* usage)
      : argc_(argc), argv_(argv), first_(first), program_(program), usage_(usage) {}

  Options& text(const char* name, std::string& out) { return add(name, Kind::kText, &out); }
  Options& number(const char* name, double& out) { return add(name, Kind::kNumber, &out); }
  Options& integer(const char* name, long& out) { return add(name, Kind::kInteger, &out); }
  Options& flag(const char* name, bool& out) { return add(name, Kind::kFlag, &out); }
  /// An option that may be given more than once: each value is appended.
  Options& texts(const char* name, std::vector<std::string>& out) { return add(name, Kind::kTexts, &out); }

  /// -1 when every option was understood (the variables are set), otherwise the exit code.
  int parse() const {
    for (int i = first_; i < argc_; ++i) {
      const Option* o = find(argv_[i]);
      if (o == nullptr) return unknown_option(program_, usage_, argv_[i]);
      if (o->kind == Kind::kFlag) {
        *static_cast<bool*>(o->out) = true;
        continue;
      }
      if (i + 1 >= argc_) return usage_error(program_, usage_, std::string("option '") + o->name + "' needs a value");
      const char* value = argv_[++i];
      if (o->kind == Kind::kText) {
        *static_cast<std::string*>(o->out) = value;
        continue;
      }
      if (o->kind == Kind::kTexts) {
        static_cast<std::vector<std::string>*>(o->out)->push_back(value);
        continue;
      }
      char* end = nullptr;
      if (o->kind == Kind::kNumber) {
        const double v = std::strtod(value, &end);
        if (end == value || *end != '\0' || !(v == v) || v > 1e300 || v < -1e300) return not_a_number(*o, value);
        *static_cast<double*>(o->out) = v;
      } else {
        const long v = std::strtol(value, &end, 10);
        if (end == value || *end != '\0') return not_a_number(*o, value);
        *static_cast<long*>(o->out) = v;
      }
    }
    return -1;
  }

 private:
  enum class Kind { kText, kTexts, kNumber, kInteger, kFlag };
  struct Option {
    const char* name;
    Kind kind;
    void* out;
  };
  static constexpr int kMaxOptions = 24;

  Options& add(const char* name, Kind kind, void* out) {
    if (count_ < kMaxOptions) options_[count_++] = Option{name, kind, out};
    return *this;
  }
  const Option* find(const char* name) const {
    for (int k = 0; k < count_; ++k) {
      if (std::strcmp(options_[k].name, name) == 0) return &options_[k];
    }
    return nullptr;
  }
  int not_a_number(const Option& o, const char* value) const {
    return usage_error(program_, usage_,
                       std::string("option '") + o.name + "': '" + value + "' is not " +
                           (o.kind == Kind::kNumber ? "a number" : "an integer"));
  }

  int argc_;
  char** argv_;
  int first_;
  const char* program_;
  const char* usage_;
  Option options_[kMaxOptions]{};
  int count_ = 0;
};

}  // namespace cfk::cli
