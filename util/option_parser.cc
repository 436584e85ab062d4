#include "util/option_parser.h"

#include <cstdio>
#include <sstream>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {

namespace {
std::string FormatDouble(double value) {
  std::ostringstream stream;
  stream << value;
  return stream.str();
}
}  // namespace

OptionParser::OptionParser(std::string usage, std::string summary)
    : usage_(std::move(usage)), summary_(std::move(summary)) {}

OptionParser::Option& OptionParser::Add(const std::string& name, const std::string& help,
                                        bool required) {
  Option option;
  option.name = name;
  option.help = help;
  option.required = required;
  options_.push_back(std::move(option));
  return options_.back();
}

void OptionParser::AddString(const std::string& name, std::string* value, const std::string& help,
                             bool required) {
  Option& option = Add(name, help, required);
  option.set = [value](const std::string& text) { *value = text; };
  option.get = [value] { return *value; };
}

void OptionParser::AddInt(const std::string& name, int64_t* value, const std::string& help,
                          bool required) {
  Option& option = Add(name, help, required);
  option.set = [value, name](const std::string& text) {
    const auto parsed = ParseInt64(text);
    if (!parsed) Fail("--", name, ": expected an integer, got '", text, "'");
    *value = *parsed;
  };
  option.get = [value] { return std::to_string(*value); };
}

void OptionParser::AddInt(const std::string& name, int* value, const std::string& help,
                          bool required) {
  Option& option = Add(name, help, required);
  option.set = [value, name](const std::string& text) {
    const auto parsed = ParseInt64(text);
    if (!parsed || *parsed < INT32_MIN || *parsed > INT32_MAX) {
      Fail("--", name, ": expected an integer, got '", text, "'");
    }
    *value = static_cast<int>(*parsed);
  };
  option.get = [value] { return std::to_string(*value); };
}

void OptionParser::AddDouble(const std::string& name, double* value, const std::string& help,
                             bool required) {
  Option& option = Add(name, help, required);
  option.set = [value, name](const std::string& text) {
    const auto parsed = ParseDouble(text);
    if (!parsed) Fail("--", name, ": expected a number, got '", text, "'");
    *value = *parsed;
  };
  option.get = [value] { return FormatDouble(*value); };
}

void OptionParser::AddChoice(const std::string& name, std::string* value,
                             const std::vector<std::string>& choices, const std::string& help,
                             bool required) {
  Check(!choices.empty(), "--", name, ": a choice option needs at least one choice");
  Option& option = Add(name, help, required);
  option.value_name = Join(choices, "|");
  option.set = [value, name, choices](const std::string& text) {
    for (const std::string& choice : choices) {
      if (text == choice) {
        *value = text;
        return;
      }
    }
    Fail("--", name, ": '", text, "' is not one of ", Join(choices, ", "));
  };
  option.get = [value] { return *value; };
}

void OptionParser::AddFlag(const std::string& name, bool* value, const std::string& help) {
  Option& option = Add(name, help, false);
  option.is_flag = true;
  option.set = [value](const std::string&) { *value = true; };
  option.get = [value] { return std::string(*value ? "true" : "false"); };
}

void OptionParser::AddAlias(const std::string& old_name, const std::string& new_name) {
  Option* option = Find(new_name);
  Check(option != nullptr, "alias --", old_name, ": no option --", new_name);
  Check(Find(old_name) == nullptr && aliases_.count(old_name) == 0, "alias --", old_name,
        ": the name is already taken");
  aliases_[old_name] = new_name;
  option->aliases.push_back(old_name);
}

OptionParser::Option* OptionParser::Find(const std::string& name) {
  for (Option& candidate : options_) {
    if (candidate.name == name) return &candidate;
  }
  return nullptr;
}

void OptionParser::AddPositional(const std::string& name, std::string* value,
                                 const std::string& help, bool required) {
  Option option;
  option.name = name;
  option.help = help;
  option.required = required;
  option.set = [value](const std::string& text) { *value = text; };
  option.get = [value] { return *value; };
  positionals_.push_back(std::move(option));
}

bool OptionParser::Parse(int argc, const char* const* argv) {
  std::vector<std::string> args;
  for (int i = 0; i < argc; ++i) args.emplace_back(argv[i]);
  return Parse(args);
}

bool OptionParser::Parse(const std::vector<std::string>& args) {
  size_t next_positional = 0;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(Help().c_str(), stdout);
      return false;
    }
    if (StartsWith(arg, "--")) {
      std::string name = arg.substr(2);
      std::string value;
      bool has_value = false;
      const size_t eq = name.find('=');
      if (eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_value = true;
      }
      Option* option = Find(name);
      if (option == nullptr) {
        const auto alias = aliases_.find(name);
        if (alias == aliases_.end()) Fail("unknown option --", name, " (see --help)");
        std::fprintf(stderr, "warning: --%s is deprecated, use --%s\n", name.c_str(),
                     alias->second.c_str());
        name = alias->second;
        option = Find(name);
      }
      if (option->is_flag) {
        if (has_value) Fail("--", name, " takes no value");
      } else if (!has_value) {
        if (i + 1 >= args.size()) Fail("--", name, " needs a value");
        value = args[++i];
      }
      option->set(value);
      option->seen = true;
      continue;
    }
    if (next_positional >= positionals_.size()) Fail("unexpected argument '", arg, "'");
    positionals_[next_positional].set(arg);
    positionals_[next_positional].seen = true;
    ++next_positional;
  }
  for (const Option& option : positionals_) {
    if (option.required && !option.seen) Fail("missing argument ", option.name, " (see --help)");
  }
  for (const Option& option : options_) {
    if (option.required && !option.seen) Fail("missing option --", option.name, " (see --help)");
  }
  return true;
}

std::string OptionParser::Help() const {
  std::ostringstream out;
  out << "usage: " << usage_ << "\n\n" << summary_ << "\n";
  if (!positionals_.empty()) {
    out << "\narguments:\n";
    for (const Option& option : positionals_) {
      out << "  " << option.name << (option.required ? "  (required)" : "  (optional)")
          << "\n      " << option.help << "\n";
    }
  }
  out << "\noptions:\n";
  for (const Option& option : options_) {
    out << "  --" << option.name;
    if (!option.is_flag) out << " " << option.value_name;
    if (option.required) out << "  (required)";
    for (const std::string& alias : option.aliases) out << "  (was --" << alias << ", deprecated)";
    out << "\n      " << option.help;
    const std::string current = option.get();
    if (!option.is_flag && !option.required && !current.empty()) {
      out << " [default: " << current << "]";
    }
    out << "\n";
  }
  out << "  --help\n      Show this help and exit.\n";
  return out.str();
}

std::map<std::string, std::string> OptionParser::Values() const {
  std::map<std::string, std::string> values;
  for (const Option& option : positionals_) values[option.name] = option.get();
  for (const Option& option : options_) values[option.name] = option.get();
  return values;
}

}  // namespace dnd
