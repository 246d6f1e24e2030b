// meshmatch — QAPLIB problem (.dat) and solution (.sln) files.
//
// .dat: n, then matrix A (flow), then matrix B (distance), whitespace separated; the cost of
// a permutation p is Σ_ij A_ij B_{p(i)p(j)} (qap_problem.h). Some files (esc8b–f and several
// QAPLIB-More instances) have the header "n value": a second header token is recognised
// (and skipped) exactly when the file holds 2n² + 2 numbers instead of 2n² + 1.
// .sln: "n cost" followed by a 1-based permutation, separated by blanks and/or commas. Some
// .sln files list the inverse permutation; qaplib_resolve_solution picks the right one.
#pragma once

#include <string>
#include <vector>

#include <meshmatch/qap/qap_problem.h>

namespace meshmatch {

struct QaplibSolution {
  int n = 0;
  double cost = 0;               // as stated in the file
  std::vector<int> permutation;  // 0-based, as listed
};

// Throws Error: Io (cannot open), Parse (not a valid QAPLIB file: bad token, wrong count,
// bad n, non-finite value).
QapProblem read_qaplib(const std::string& path);
QapProblem parse_qaplib(const std::string& text, const std::string& what = "QAPLIB data");
QaplibSolution read_qaplib_solution(const std::string& path);
QaplibSolution parse_qaplib_solution(const std::string& text, const std::string& what = "QAPLIB solution");

struct ResolvedSolution {
  std::vector<int> permutation;  // the listed permutation or its inverse
  double cost = 0;               // its cost on the problem
  bool inverted = false;         // the file lists the inverse permutation
  bool matches = false;          // cost == the stated cost
};
// Chooses the listed permutation or its inverse, whichever has the stated cost (preferring
// the listed one); if neither has it (e.g. kra32.sln), returns the cheaper with matches=false.
ResolvedSolution qaplib_resolve_solution(const QapProblem& P, const QaplibSolution& sol);

// The rows of a tab-separated table such as ../shared/data/qaplib/optimal_values.tsv (set,
// name, n, OPT, BKS, …), split into cells; empty lines and '#' comments skipped. Throws Error
// (Io) when the file cannot be opened.
std::vector<std::vector<std::string>> read_tsv_rows(const std::string& path);

}  // namespace meshmatch
