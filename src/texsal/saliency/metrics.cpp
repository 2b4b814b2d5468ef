#include "texsal/saliency/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "texsal/mesh/error.h"

namespace texsal {

namespace {

constexpr double kEps = 2.220446049250313e-16;

void check(const char* metric, const std::vector<float>& a, const char* what, size_t n,
           bool nonnegative = false) {
  if (a.size() != n) {
    throw InvalidInputError(std::string(metric) + ": " + what + " has " + std::to_string(a.size()) +
                            " values but the prediction has " + std::to_string(n) +
                            "; pass one value per face");
  }
  for (size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i]) || (nonnegative && a[i] < 0)) {
      throw InvalidInputError(
          std::string(metric) + ": " + what + " value at face " + std::to_string(i) + " is " +
          std::to_string(a[i]) +
          (nonnegative ? "; maps must be finite and >= 0" : "; must be finite"));
    }
  }
}

void check_inputs(const char* metric, const std::vector<float>& pred, const std::vector<float>* gt,
                  const std::vector<float>& areas, bool nonnegative) {
  check(metric, pred, "prediction", pred.size(), nonnegative);
  if (gt) check(metric, *gt, "ground truth", pred.size(), nonnegative);
  if (!areas.empty()) check(metric, areas, "areas", pred.size(), true);
}

double weight(const std::vector<float>& areas, size_t i) {
  return areas.empty() ? 1.0 : static_cast<double>(areas[i]);
}

MetricValue undefined(double value, std::string warning) {
  MetricValue v;
  v.value = value;
  v.defined = false;
  v.warning = std::move(warning);
  return v;
}

/// Weighted distribution after min-max: a_i (x_i - min) / sum; nullopt-like flag when constant.
bool minmax_distribution(const std::vector<float>& x, const std::vector<float>& areas,
                         std::vector<double>* out) {
  const auto [mn, mx] = std::minmax_element(x.begin(), x.end());
  const double lo = *mn, span = static_cast<double>(*mx) - lo;
  out->assign(x.size(), 0.0);
  double sum = 0;
  if (span > 0) {
    for (size_t i = 0; i < x.size(); ++i)
      sum += ((*out)[i] = weight(areas, i) * (x[i] - lo) / span);
  }
  if (!(sum > 0)) {  // constant map (or all weight on the minimum faces): uniform by area
    sum = 0;
    for (size_t i = 0; i < x.size(); ++i) sum += ((*out)[i] = weight(areas, i));
    if (!(sum > 0)) return false;
    for (double& v : *out) v /= sum;
    return false;
  }
  for (double& v : *out) v /= sum;
  return true;
}

}  // namespace

MetricValue metric_cc(const std::vector<float>& pred, const std::vector<float>& gt,
                      const std::vector<float>& areas) {
  check_inputs("CC", pred, &gt, areas, false);
  double sw = 0, mp = 0, mg = 0;
  for (size_t i = 0; i < pred.size(); ++i) {
    const double w = weight(areas, i);
    sw += w;
    mp += w * pred[i];
    mg += w * gt[i];
  }
  if (!(sw > 0)) return undefined(0, "empty maps; CC set to 0");
  mp /= sw;
  mg /= sw;
  double cov = 0, vp = 0, vg = 0;
  for (size_t i = 0; i < pred.size(); ++i) {
    const double w = weight(areas, i), dp = pred[i] - mp, dg = gt[i] - mg;
    cov += w * dp * dg;
    vp += w * dp * dp;
    vg += w * dg * dg;
  }
  if (!(vp > 0) || !(vg > 0)) {
    return undefined(
        0, std::string(!(vp > 0) ? "prediction" : "ground truth") + " is constant; CC set to 0");
  }
  MetricValue v;
  v.value = std::max(-1.0, std::min(1.0, cov / std::sqrt(vp * vg)));
  return v;
}

MetricValue metric_sim(const std::vector<float>& pred, const std::vector<float>& gt,
                       const std::vector<float>& areas) {
  check_inputs("SIM", pred, &gt, areas, true);
  if (pred.empty()) return undefined(0, "empty maps; SIM set to 0");
  std::vector<double> p, g;
  const bool pok = minmax_distribution(pred, areas, &p);
  const bool gok = minmax_distribution(gt, areas, &g);
  double s = 0;
  for (size_t i = 0; i < p.size(); ++i) s += std::min(p[i], g[i]);
  MetricValue v;
  v.value = s;
  if (!pok || !gok) {
    v.defined = false;
    v.warning = std::string(!pok ? "prediction" : "ground truth") +
                " is constant; taken as a uniform distribution";
  }
  return v;
}

MetricValue metric_kld(const std::vector<float>& pred, const std::vector<float>& gt,
                       const std::vector<float>& areas) {
  check_inputs("KLD", pred, &gt, areas, true);
  if (pred.empty()) return undefined(0, "empty maps; KLD set to 0");
  auto distribution = [&](const std::vector<float>& x, std::vector<double>* out) {
    out->resize(x.size());
    double sum = 0;
    for (size_t i = 0; i < x.size(); ++i) sum += ((*out)[i] = weight(areas, i) * x[i]);
    bool ok = sum > 0;
    if (!ok) {
      sum = 0;
      for (size_t i = 0; i < x.size(); ++i) sum += ((*out)[i] = weight(areas, i));
    }
    for (double& v : *out) v = sum > 0 ? v / sum : 0.0;
    return ok;
  };
  std::vector<double> p, g;
  const bool pok = distribution(pred, &p);
  const bool gok = distribution(gt, &g);
  double k = 0;
  for (size_t i = 0; i < p.size(); ++i) k += g[i] * std::log(kEps + g[i] / (p[i] + kEps));
  MetricValue v;
  v.value = k;
  if (!pok || !gok) {
    v.defined = false;
    v.warning = std::string(!pok ? "prediction" : "ground truth") +
                " sums to 0; taken as a uniform distribution";
  }
  return v;
}

MetricValue metric_se(const std::vector<float>& pred, const std::vector<float>& gt,
                      const std::vector<float>& areas) {
  check_inputs("SE", pred, &gt, areas, false);
  double sw = 0, s = 0;
  for (size_t i = 0; i < pred.size(); ++i) {
    const double w = weight(areas, i), d = static_cast<double>(pred[i]) - gt[i];
    sw += w;
    s += w * d * d;
  }
  if (!(sw > 0)) return undefined(0, "empty maps; SE set to 0");
  MetricValue v;
  v.value = s / sw;
  return v;
}

MetricValue metric_nss(const std::vector<float>& pred, const std::vector<float>& fixations,
                       const std::vector<float>& areas) {
  check_inputs("NSS", pred, &fixations, areas, false);
  const size_t n = pred.size();
  double sw = 0, m = 0;
  for (size_t i = 0; i < n; ++i) {
    sw += weight(areas, i);
    m += weight(areas, i) * pred[i];
  }
  double fw = 0;
  for (size_t i = 0; i < n; ++i)
    if (fixations[i] > 0) fw += weight(areas, i);
  if (!(fw > 0)) return undefined(0, "no fixated face; NSS set to 0");
  if (n < 2 || !(sw > 0)) return undefined(0, "fewer than 2 faces; NSS set to 0");
  m /= sw;
  double var = 0;
  for (size_t i = 0; i < n; ++i) var += weight(areas, i) * (pred[i] - m) * (pred[i] - m);
  var = var / sw * static_cast<double>(n) / static_cast<double>(n - 1);
  if (!(var > 0)) return undefined(0, "prediction is constant; NSS set to 0");
  const double sd = std::sqrt(var);
  double z = 0;
  for (size_t i = 0; i < n; ++i)
    if (fixations[i] > 0) z += weight(areas, i) * (pred[i] - m) / sd;
  MetricValue v;
  v.value = z / fw;
  return v;
}

MetricValue metric_auc_judd(const std::vector<float>& pred, const std::vector<float>& fixations,
                            const AucOptions& options, const std::vector<float>& areas) {
  check_inputs("AUC-Judd", pred, &fixations, areas, false);
  const size_t n = pred.size();
  std::vector<double> s(pred.begin(), pred.end());
  if (options.jitter) {
    std::mt19937_64 rng(options.seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (double& x : s) x += u(rng) / 1e7;
  }
  double fix_w = 0, non_w = 0;
  size_t nfix = 0;
  for (size_t i = 0; i < n; ++i) {
    if (fixations[i] > 0) {
      fix_w += weight(areas, i);
      ++nfix;
    } else {
      non_w += weight(areas, i);
    }
  }
  if (nfix == 0 || !(fix_w > 0)) return undefined(0.5, "no fixated face; AUC set to 0.5");
  if (nfix == n || !(non_w > 0)) return undefined(0.5, "every face is fixated; AUC set to 0.5");
  const auto [mn, mx] = std::minmax_element(s.begin(), s.end());
  if (!(*mx > *mn)) return undefined(0.5, "prediction is constant; AUC set to 0.5");
  // Sweep faces in descending order; at each fixated face (a threshold) record tp and fp. Ties are
  // handled as ">= threshold": all faces equal to the threshold are above it.
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return s[a] > s[b]; });
  std::vector<double> tp{0.0}, fp{0.0};
  double above_fix = 0, above_non = 0;
  size_t k = 0, fixated_seen = 0, above_fix_n = 0;
  while (k < n) {
    // Take the whole group of equal values.
    size_t e = k;
    size_t group_fix = 0;
    double gf = 0, gn = 0;
    while (e < n && s[order[e]] == s[order[k]]) {
      const int32_t i = order[e];
      if (fixations[i] > 0) {
        gf += weight(areas, i);
        ++group_fix;
      } else {
        gn += weight(areas, i);
      }
      ++e;
    }
    above_fix += gf;
    above_fix_n += group_fix;
    above_non += gn;
    for (size_t t = 0; t < group_fix; ++t) {
      // Unweighted with python_off_by_one: tp = i / N_fix for the i-th threshold (0-based).
      double tpv = above_fix / fix_w, fpv = above_non / non_w;
      if (options.python_off_by_one && areas.empty()) {
        // Published Python: tp = i / N_fix, fp = (#{s >= t_i} - i) / (N_pix - N_fix), 0-based i.
        tpv = static_cast<double>(fixated_seen) / static_cast<double>(nfix);
        fpv = (static_cast<double>(above_fix_n) + above_non - static_cast<double>(fixated_seen)) /
              non_w;
      }
      tp.push_back(tpv);
      fp.push_back(fpv);
      ++fixated_seen;
    }
    k = e;
  }
  tp.push_back(1.0);
  fp.push_back(1.0);
  double auc = 0;
  for (size_t i = 1; i < tp.size(); ++i) auc += (fp[i] - fp[i - 1]) * (tp[i] + tp[i - 1]) / 2;
  MetricValue v;
  v.value = auc;
  return v;
}

MetricValue metric_auc_borji(const std::vector<float>& pred, const std::vector<float>& fixations,
                             const AucOptions& options, const std::vector<float>& areas) {
  check_inputs("AUC-Borji", pred, &fixations, areas, false);
  const size_t n = pred.size();
  std::vector<int32_t> fixated;
  for (size_t i = 0; i < n; ++i)
    if (fixations[i] > 0) fixated.push_back(static_cast<int32_t>(i));
  if (fixated.size() < 2) return undefined(0.5, "fewer than 2 fixated faces; AUC set to 0.5");
  const auto [mn, mx] = std::minmax_element(pred.begin(), pred.end());
  if (!(*mx > *mn)) return undefined(0.5, "prediction is constant; AUC set to 0.5");
  if (!(options.step > 0) || options.splits < 1) {
    throw InvalidInputError("AUC-Borji: step must be > 0 and splits >= 1");
  }
  const double lo = *mn, span = static_cast<double>(*mx) - lo;
  std::vector<double> s(n);
  for (size_t i = 0; i < n; ++i) s[i] = (pred[i] - lo) / span;
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<size_t> uniform(0, n - 1);
  std::discrete_distribution<size_t> by_area;
  if (!areas.empty()) by_area = std::discrete_distribution<size_t>(areas.begin(), areas.end());
  double fix_w = 0;
  for (int32_t i : fixated) fix_w += weight(areas, i);
  const size_t nfix = fixated.size();
  double total = 0;
  std::vector<double> rnd(nfix);
  for (int split = 0; split < options.splits; ++split) {
    double top = 0;
    for (int32_t i : fixated) top = std::max(top, s[i]);
    for (size_t r = 0; r < nfix; ++r) {
      rnd[r] = s[areas.empty() ? uniform(rng) : by_area(rng)];
      top = std::max(top, rnd[r]);
    }
    // Thresholds arange(0, top + step, step), descending; endpoints (0,0) and (1,1).
    const int count = static_cast<int>(std::ceil((top + options.step) / options.step - 1e-12));
    std::vector<double> tp{0.0}, fp{0.0};
    for (int t = count - 1; t >= 0; --t) {
      const double thr = t * options.step;
      double a = 0, b = 0;
      for (int32_t i : fixated)
        if (s[i] >= thr) a += weight(areas, i);
      for (double x : rnd)
        if (x >= thr) b += 1;
      tp.push_back(a / fix_w);
      fp.push_back(b / static_cast<double>(nfix));
    }
    tp.push_back(1.0);
    fp.push_back(1.0);
    double auc = 0;
    for (size_t i = 1; i < tp.size(); ++i) auc += (fp[i] - fp[i - 1]) * (tp[i] + tp[i - 1]) / 2;
    total += auc;
  }
  MetricValue v;
  v.value = total / options.splits;
  return v;
}

std::vector<std::string> MetricReport::warnings() const {
  std::vector<std::string> out;
  const std::pair<const char*, const MetricValue*> all[] = {{"CC", &cc},
                                                            {"SIM", &sim},
                                                            {"KLD", &kld},
                                                            {"SE", &se},
                                                            {"NSS", &nss},
                                                            {"AUC-Judd", &auc_judd},
                                                            {"AUC-Borji", &auc_borji}};
  for (const auto& [name, v] : all)
    if (!v->defined) out.push_back(std::string(name) + ": " + v->warning);
  return out;
}

MetricReport compute_metrics(const std::vector<float>& pred, const std::vector<float>& gt,
                             const std::vector<float>& fixations, const std::vector<float>& areas,
                             const AucOptions& options) {
  MetricReport r;
  r.cc = metric_cc(pred, gt, areas);
  r.sim = metric_sim(pred, gt, areas);
  r.kld = metric_kld(pred, gt, areas);
  r.se = metric_se(pred, gt, areas);
  if (fixations.empty()) {
    r.nss = undefined(0, "no fixation map; NSS set to 0");
    r.auc_judd = undefined(0.5, "no fixation map; AUC set to 0.5");
    r.auc_borji = undefined(0.5, "no fixation map; AUC set to 0.5");
  } else {
    r.nss = metric_nss(pred, fixations, areas);
    r.auc_judd = metric_auc_judd(pred, fixations, options, areas);
    r.auc_borji = metric_auc_borji(pred, fixations, options, areas);
  }
  return r;
}

}  // namespace texsal
