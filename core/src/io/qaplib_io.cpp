// meshmatch — QAPLIB reader.
#include <meshmatch/io/qaplib_io.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <meshmatch/util/error.h>

namespace meshmatch {

namespace {

constexpr std::size_t kMaxFileBytes = std::size_t(1) << 30;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::Io, "cannot open '" + path + "'");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error(ErrorKind::Io, "cannot read '" + path + "'");
  if (static_cast<std::size_t>(size) > kMaxFileBytes) throw Error(ErrorKind::TooLarge, "'" + path + "' is larger than 1 GiB");
  in.seekg(0, std::ios::beg);
  std::string s(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(&s[0], size)) throw Error(ErrorKind::Io, "cannot read '" + path + "'");
  return s;
}

// Splits on blanks and commas; every token must be a finite number.
std::vector<double> numbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  const char* p = text.data();
  const char* end = p + text.size();
  std::string tok;
  auto sep = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v' || c == ','; };
  while (p < end) {
    while (p < end && sep(*p)) ++p;
    if (p >= end) break;
    const char* s = p;
    while (p < end && !sep(*p)) ++p;
    if (p - s > 64) throw Error(ErrorKind::Parse, what + ": overlong token");
    tok.assign(s, p);
    char* e = nullptr;
    errno = 0;
    const double v = std::strtod(tok.c_str(), &e);
    if (e != tok.c_str() + tok.size()) throw Error(ErrorKind::Parse, what + ": '" + tok + "' is not a number");
    if (!std::isfinite(v)) throw Error(ErrorKind::Parse, what + ": non-finite value '" + tok + "'");
    out.push_back(v);
  }
  return out;
}

int header_n(const std::vector<double>& v, const std::string& what) {
  if (v.empty()) throw Error(ErrorKind::Parse, what + ": empty file");
  const double n = v[0];
  if (n != std::floor(n) || n < 1) throw Error(ErrorKind::Parse, what + ": the size n must be a positive integer");
  if (n > 46340) {  // (the message prints n as a double: a huge n does not fit an integer, found by fuzzing)
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", n);
    throw Error(ErrorKind::Parse, what + ": n = " + buf + " is implausibly large");
  }
  return static_cast<int>(n);
}

}  // namespace

QapProblem parse_qaplib(const std::string& text, const std::string& what) {
  const std::vector<double> v = numbers(text, what);
  const int n = header_n(v, what);
  const std::size_t nn = static_cast<std::size_t>(n) * n;
  std::size_t pos;
  if (v.size() == 2 * nn + 1) pos = 1;
  else if (v.size() == 2 * nn + 2) pos = 2;  // "n value" header (esc8b–f): skip the 2nd token
  else
    throw Error(ErrorKind::Parse, what + ": expected " + std::to_string(2 * nn + 1) + " numbers for n = " + std::to_string(n) +
                                      ", found " + std::to_string(v.size()));
  Eigen::MatrixXd A(n, n), B(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = v[pos++];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) B(i, j) = v[pos++];
  return qap_from_matrices(A, B);
}

QapProblem read_qaplib(const std::string& path) { return parse_qaplib(slurp(path), path); }

QaplibSolution parse_qaplib_solution(const std::string& text, const std::string& what) {
  const std::vector<double> v = numbers(text, what);
  const int n = header_n(v, what);
  if (v.size() != static_cast<std::size_t>(n) + 2)
    throw Error(ErrorKind::Parse, what + ": expected n, the cost and " + std::to_string(n) + " indices, found " +
                                      std::to_string(v.size()) + " numbers");
  QaplibSolution s;
  s.n = n;
  s.cost = v[1];
  for (int i = 0; i < n; ++i) {
    const double x = v[static_cast<std::size_t>(i) + 2];
    if (x != std::floor(x) || x < 1 || x > n) throw Error(ErrorKind::Parse, what + ": permutation entries must be in 1..n");
    s.permutation.push_back(static_cast<int>(x) - 1);
  }
  if (!is_permutation(s.permutation, n)) throw Error(ErrorKind::Parse, what + ": the indices are not a permutation");
  return s;
}

QaplibSolution read_qaplib_solution(const std::string& path) { return parse_qaplib_solution(slurp(path), path); }

ResolvedSolution qaplib_resolve_solution(const QapProblem& P, const QaplibSolution& sol) {
  if (sol.n != P.n) throw Error(ErrorKind::Usage, "QAPLIB solution size differs from the problem size");
  const double tol = P.integral ? 0.5 : 1e-9 * std::max(1.0, std::fabs(sol.cost));
  ResolvedSolution direct, inverse;
  direct.permutation = sol.permutation;
  direct.cost = qap_cost(P, direct.permutation);
  direct.matches = std::fabs(direct.cost - sol.cost) <= tol;
  if (direct.matches) return direct;
  inverse.permutation = inverse_permutation(sol.permutation);
  inverse.cost = qap_cost(P, inverse.permutation);
  inverse.inverted = true;
  inverse.matches = std::fabs(inverse.cost - sol.cost) <= tol;
  if (inverse.matches) return inverse;
  return inverse.cost < direct.cost ? inverse : direct;
}

std::vector<std::vector<std::string>> read_tsv_rows(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorKind::Io, "cannot open '" + path + "'");
  std::vector<std::vector<std::string>> rows;
  std::string line, cell;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> c;
    std::stringstream ss(line);
    while (std::getline(ss, cell, '\t')) c.push_back(cell);
    rows.push_back(std::move(c));
  }
  return rows;
}

}  // namespace meshmatch
