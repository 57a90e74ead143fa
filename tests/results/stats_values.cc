// stats_values IN OUT: the statistics library on the cases of IN, one result line per case in OUT,
// for tests/results/check_stats_scipy.py to compare with SciPy. Cases, one a line, numbers in
// text that round-trips:
//   wilcoxon d1 d2 ...               -> wilcoxon n n_zero exact ties w_plus z p_two_sided p_less p_greater
//   holm p1 p2 ...                   -> holm adj1 adj2 ...
//   mean_ci SEED B LEVEL x1 x2 ...   -> mean_ci estimate lo hi method, then boot s1 .. sB (the
//                                       resampled means, in resample order)
//   improvement_ci SEED B LEVEL n m1 .. mn b1 .. bn
//                                    -> improvement_ci estimate lo hi method, then boot s1 .. sB
// Exit status 1 naming the line on a malformed case.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bacsim/results/stats.h"

namespace brs = bacsim::results;

namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::vector<double> Rest(std::istringstream& in) {
  std::vector<double> v;
  double x = 0.0;
  while (in >> x) v.push_back(x);
  if (!in.eof()) throw std::invalid_argument("not a number");
  return v;
}

std::string Wilcoxon(std::istringstream& in) {
  const brs::WilcoxonResult r = brs::WilcoxonSignedRank(Rest(in));
  return "wilcoxon " + std::to_string(r.n) + " " + std::to_string(r.n_zero) + " " + (r.exact ? "1" : "0") + " " +
         (r.ties ? "1" : "0") + " " + Num(r.w_plus) + " " + Num(r.z) + " " + Num(r.p_two_sided) + " " + Num(r.p_less) +
         " " + Num(r.p_greater);
}

std::string Holm(std::istringstream& in) {
  std::string line = "holm";
  for (double p : brs::HolmAdjust(Rest(in))) line += " " + Num(p);
  return line;
}

// The interval of `statistic` as the library computes it (BCa), and the resampled values.
std::string Interval(const std::string& name, const brs::IndexStatistic& statistic, int n, uint64_t seed, int resamples,
                     double level) {
  const auto idx = brs::BootstrapIndices(n, resamples, seed);
  const brs::ConfidenceInterval ci = brs::BootstrapCi(statistic, n, idx, level, brs::CiMethod::kBca);
  std::string out = name + " " + Num(ci.estimate) + " " + Num(ci.lo) + " " + Num(ci.hi) + " " + ci.method + "\nboot";
  for (const auto& row : idx) out += " " + Num(statistic(row));
  return out;
}

std::string Ci(const std::string& kind, std::istringstream& in) {
  unsigned long long seed = 0;
  int resamples = 0;
  double level = 0.0;
  if (!(in >> seed >> resamples >> level)) throw std::invalid_argument("expected SEED B LEVEL");
  if (kind == "mean_ci") {
    const std::vector<double> x = Rest(in);
    const auto mean = [&](const std::vector<int>& idx) {
      double s = 0.0;
      for (int i : idx) s += x[i];
      return s / static_cast<double>(idx.size());
    };
    return Interval(kind, mean, static_cast<int>(x.size()), seed, resamples, level);
  }
  std::vector<double> v = Rest(in);
  if (v.empty() || v.size() % 2 != 1 || static_cast<size_t>(v[0]) * 2 + 1 != v.size())
    throw std::invalid_argument("expected n, n method errors and n baseline errors");
  const int n = static_cast<int>(v[0]);
  const std::vector<double> m(v.begin() + 1, v.begin() + 1 + n), b(v.begin() + 1 + n, v.end());
  const auto improvement = [&](const std::vector<int>& idx) {
    double sm = 0.0, sb = 0.0;
    for (int i : idx) sm += m[i], sb += b[i];
    return 100.0 * (1.0 - sm / sb);
  };
  return Interval(kind, improvement, n, seed, resamples, level);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: stats_values IN OUT\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::cerr << "stats_values: cannot read " << argv[1] << "\n";
    return 1;
  }
  std::ostringstream out;
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    std::istringstream words(line);
    std::string kind;
    if (!(words >> kind)) continue;
    try {
      if (kind == "wilcoxon")
        out << Wilcoxon(words) << "\n";
      else if (kind == "holm")
        out << Holm(words) << "\n";
      else if (kind == "mean_ci" || kind == "improvement_ci")
        out << Ci(kind, words) << "\n";
      else
        throw std::invalid_argument("unknown case '" + kind + "'");
    } catch (const std::exception& e) {
      std::cerr << "stats_values: " << argv[1] << ":" << no << ": " << e.what() << "\n";
      return 1;
    }
  }
  std::ofstream f(argv[2]);
  f << out.str();
  if (!f.flush()) {
    std::cerr << "stats_values: cannot write " << argv[2] << "\n";
    return 1;
  }
  return 0;
}
