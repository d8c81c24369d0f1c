#pragma once

#include <cstdio>
#include <cstring>
#include <string>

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

}  // namespace cfk::cli
