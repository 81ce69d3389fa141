#include "mspipe/runtime/diagnostics.hpp"

#include <algorithm>

namespace mspipe {

void Diagnostics::error(const std::string& file, SourceLocation at, std::string message) {
  items_.push_back({Diagnostic::Severity::kError, file, at, std::move(message)});
}

void Diagnostics::warning(const std::string& file, SourceLocation at, std::string message) {
  items_.push_back({Diagnostic::Severity::kWarning, file, at, std::move(message)});
}

bool Diagnostics::has_errors() const { return error_count() > 0; }

std::size_t Diagnostics::error_count() const {
  return static_cast<std::size_t>(std::count_if(
      items_.begin(), items_.end(), [](const Diagnostic& d) { return d.severity == Diagnostic::Severity::kError; }));
}

std::vector<Diagnostic> Diagnostics::sorted() const {
  std::vector<Diagnostic> out = items_;
  std::stable_sort(out.begin(), out.end(), [](const Diagnostic& a, const Diagnostic& b) {
    if (a.location.line != b.location.line) return a.location.line < b.location.line;
    return a.location.column < b.location.column;
  });
  return out;
}

void Diagnostics::print(std::ostream& os) const {
  for (const auto& d : sorted()) os << format_diagnostic(d) << '\n';
}

std::string format_diagnostic(const Diagnostic& d) {
  std::string out = d.file;
  if (d.location.line > 0) out += ":" + std::to_string(d.location.line) + ":" + std::to_string(d.location.column);
  out += d.severity == Diagnostic::Severity::kError ? ": error: " : ": warning: ";
  return out + d.message;
}

namespace {
// Optimal string alignment distance: insertions, deletions, substitutions and
// swaps of neighbours ("cuont" is one edit from "count"), ignoring case.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}
}  // namespace

std::string closest_match(std::string_view name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(name, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  // Close enough to be a typo: about a third of the longer name, 1 to 3 edits.
  const std::size_t longest = std::max(name.size(), best.size());
  const std::size_t limit = std::clamp<std::size_t>((longest + 2) / 3, 1, 3);
  if (best.empty() || best == name || best_d > limit) return {};
  return best;
}

std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates) {
  std::string m = closest_match(name, candidates);
  return m.empty() ? std::string() : " (did you mean '" + m + "'?)";
}

}  // namespace mspipe
