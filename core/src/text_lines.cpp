#include "mspipe/io/text_lines.hpp"

#include <fstream>

#include "mspipe/error.hpp"

namespace mspipe {

std::string trimmed(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return {};
  return text.substr(begin, text.find_last_not_of(" \t\r\n") - begin + 1);
}

void for_each_data_line(const std::filesystem::path& file,
                        const std::function<void(const std::string& text, int number)>& on_line) {
  std::ifstream in(file);
  if (!in) throw DataError(file.string(), "cannot open");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string text = trimmed(line);
    if (text.empty() || text[0] == '#') continue;
    on_line(text, number);
  }
}

}  // namespace mspipe
