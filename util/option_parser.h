// Command-line options of one subcommand, bound straight to the variables of an Options struct.
//
// Accepts "--name value", "--name=value" and bare flags "--flag"; positional arguments in order.
// Unknown options, missing values, malformed numbers and values outside a choice list throw
// dnd::Error naming the option. --help prints each option once with its default (the bound
// variable's value before parsing), so help texts never repeat the default; required options are
// marked "(required)"; deprecated aliases are listed beside their new name.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace dnd {

// Parses the arguments of one subcommand and prints its --help.
class OptionParser {
 public:
  // Creates a parser for `usage` (e.g. "dnd validate SPLIT [options]") with a one-line summary.
  OptionParser(std::string usage, std::string summary);

  // Binds "--name VALUE" to a string.
  void AddString(const std::string& name, std::string* value, const std::string& help,
                 bool required = false);
  // Binds "--name VALUE" to an integer.
  void AddInt(const std::string& name, int64_t* value, const std::string& help,
              bool required = false);
  // Binds "--name VALUE" to an int.
  void AddInt(const std::string& name, int* value, const std::string& help, bool required = false);
  // Binds "--name VALUE" to a double.
  void AddDouble(const std::string& name, double* value, const std::string& help,
                 bool required = false);
  // Binds "--name VALUE" to a string that must be one of `choices` (listed in --help). An empty
  // initial value means "unset" and is left alone when the option is not given.
  void AddChoice(const std::string& name, std::string* value,
                 const std::vector<std::string>& choices, const std::string& help,
                 bool required = false);
  // Binds a bare "--name" flag to a bool (set to true when present).
  void AddFlag(const std::string& name, bool* value, const std::string& help);
  // Binds the next positional argument to a string.
  void AddPositional(const std::string& name, std::string* value, const std::string& help,
                     bool required = true);

  // Makes "--old_name" a deprecated spelling of the already added "--new_name": it keeps working
  // and prints one line "warning: --old_name is deprecated, use --new_name" to stderr.
  void AddAlias(const std::string& old_name, const std::string& new_name);

  // Parses argv[0..argc) (the subcommand's own arguments, without "dnd NAME"). Returns false
  // when --help was requested and printed to stdout; throws dnd::Error on bad arguments.
  bool Parse(int argc, const char* const* argv);
  // Parses a vector of arguments (as Parse above).
  bool Parse(const std::vector<std::string>& args);

  // Returns the --help text.
  std::string Help() const;

  // Returns every option's final value as text, for provenance records.
  std::map<std::string, std::string> Values() const;

 private:
  struct Option {
    std::string name;
    std::string help;
    std::string value_name = "VALUE";
    std::vector<std::string> aliases;
    bool is_flag = false;
    bool required = false;
    bool seen = false;
    std::function<void(const std::string&)> set;
    std::function<std::string()> get;
  };
  Option& Add(const std::string& name, const std::string& help, bool required);
  Option* Find(const std::string& name);

  std::string usage_;
  std::string summary_;
  std::vector<Option> options_;
  std::vector<Option> positionals_;
  std::map<std::string, std::string> aliases_;  // Deprecated name -> current name.
};

}  // namespace dnd
