#include "option_owners.hpp"

#include <stdexcept>

#include "cli_common.hpp"

namespace accelid::cli {
namespace {

bool lists(std::string_view methods, std::string_view method) {
  std::size_t start = 0;
  while (start <= methods.size()) {
    const std::size_t comma = methods.find(',', start);
    const std::string_view item =
        methods.substr(start, comma == std::string_view::npos ? methods.npos : comma - start);
    if (item == method) return true;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return false;
}

std::string spaced(std::string_view methods) {
  std::string out;
  for (char c : methods) {
    if (c == ',')
      out += ", ";
    else
      out += c;
  }
  return out;
}

}  // namespace

void refuse_foreign_options(const CLI::App& cmd, std::string_view method, std::span<const OptionOwner> owners,
                            std::string_view selector) {
  for (const OptionOwner& row : owners) {
    const CLI::Option* option = cmd.get_option_no_throw(std::string(row.flag));
    if (option == nullptr)
      throw std::logic_error("option table names " + std::string(row.flag) + ", which is not defined");
    if (option->count() == 0 || lists(row.methods, method)) continue;
    throw CliError(kExitUsage,
                   std::string(row.flag) + " is an option of " + std::string(selector) + spaced(row.methods) +
                       "; " + std::string(selector) + std::string(method) + " does not use it (remove it)");
  }
}

std::string with_flag_names(const std::string& message, std::span<const FieldFlag> fields) {
  for (const FieldFlag& f : fields) {
    const std::string_view m(message);
    if (m.size() > f.field.size() && m.substr(0, f.field.size()) == f.field &&
        (m.substr(f.field.size(), 3) == " = " || m[f.field.size()] == ':')) {
      return std::string(f.flag) + message.substr(f.field.size());
    }
  }
  return message;
}

}  // namespace accelid::cli
