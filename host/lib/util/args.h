// The one command-line convention of vsncal's commands and vsnsim: options
// `--name value` or `--name=value` (short aliases `-o value`), positional
// arguments anywhere, `--` ends the options; numbers checked strictly (the
// whole text must parse, in range). Every usage error is one line on stderr,
// "PROG: ... (see --help)", and the command exits kExitUsage.
//
//   ArgParser args("vsncal calibrate", argc, argv);
//   while (args.Next()) {
//     if (args.Is("-h", "--help")) { Usage(stdout); return kExitOk; }
//     else if (args.Is("-o", "--output")) { if (!args.Value(&output)) return kExitUsage; }
//     else if (args.Is("--threads")) { if (!args.Int(&threads, 1, 1024)) return kExitUsage; }
//     else if (args.Positional()) inputs.push_back(args.arg());
//     else return args.Unknown();
//   }
//   if (args.failed()) return kExitUsage;
#pragma once

#include <limits>
#include <string>

namespace vsn {

// Exit statuses, the same in every binary.
constexpr int kExitOk = 0;      // success
constexpr int kExitError = 1;   // bad input or a runtime error
constexpr int kExitUsage = 2;   // bad command line
constexpr int kExitPartly = 3;  // calibrate: some cameras not calibrated

class ArgParser {
 public:
  // Walks argv[first..argc); prog names the command in messages.
  ArgParser(std::string prog, int argc, char** argv, int first = 1);

  // Moves to the next argument; false at the end, or after a usage error
  // (printed; failed() is then true): a flag given `--flag=value`.
  bool Next();
  bool failed() const { return failed_; }

  // The current argument is the option `name` (or `alias`).
  bool Is(const char* name, const char* alias = nullptr) const;
  // The current argument is not an option ("-" alone is positional).
  bool Positional() const { return positional_; }
  // The current argument (an option's name without "=value").
  const std::string& arg() const { return name_; }

  // The current option's value: after '=' or the next argument. Each prints
  // its usage error and returns false when the value is missing or bad;
  // `need` replaces the range part of the message ("NAME needs NEED").
  bool Value(std::string* v, const char* need = nullptr);
  bool Int(int* v, long long lo, long long hi, const char* need = nullptr);
  bool Int(long long* v, long long lo, long long hi, const char* need = nullptr);
  bool Double(double* v, double lo, double hi, const char* need = nullptr);
  // An optional value: after '=', or the next argument when accept(it).
  bool OptionalValue(std::string* v, bool (*accept)(const std::string&));

  // "PROG: msg (see --help)"; returns kExitUsage.
  int Usage(const std::string& msg) const;
  // The current argument is not known: "unknown option --foo" or
  // "unexpected argument 'x'"; returns kExitUsage.
  int Unknown() const;

  // Lower bound for "> 0" ranges of Double.
  static constexpr double kAboveZero = std::numeric_limits<double>::denorm_min();
  static constexpr double kInf = std::numeric_limits<double>::infinity();

 private:
  bool Raw(std::string* v, const char* need);

  std::string prog_;
  int argc_;
  char** argv_;
  int i_;
  std::string name_;
  std::string inline_value_;
  bool has_inline_ = false;
  bool inline_used_ = false;
  bool positional_ = false;
  bool options_ended_ = false;
  bool failed_ = false;
};

// Strict conversions (the whole text, no leading blank, finite).
bool ParseInt64(const std::string& s, long long* v);
bool ParseFiniteDouble(const std::string& s, double* v);

}  // namespace vsn
