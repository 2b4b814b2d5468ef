#include "texsal/saliency/evaluation.h"

#include <algorithm>
#include <cstdio>

#include "texsal/mesh/error.h"

namespace texsal {

namespace {

struct Field {
  const char* key;    // JSON key
  const char* title;  // table column
  MetricValue MetricReport::*value;
  MetricMean MetricMeans::*mean;
  bool needs_fixations;
};

const Field kFields[] = {
    {"cc", "CC", &MetricReport::cc, &MetricMeans::cc, false},
    {"sim", "SIM", &MetricReport::sim, &MetricMeans::sim, false},
    {"kld", "KLD", &MetricReport::kld, &MetricMeans::kld, false},
    {"se", "SE", &MetricReport::se, &MetricMeans::se, false},
    {"nss", "NSS", &MetricReport::nss, &MetricMeans::nss, true},
    {"auc_judd", "AUC-J", &MetricReport::auc_judd, &MetricMeans::auc_judd, true},
    {"auc_borji", "AUC-B", &MetricReport::auc_borji, &MetricMeans::auc_borji, true},
};

void add_warnings(const MeshEvaluation& m, const MetricReport& r, const std::string& tag,
                  std::vector<std::string>& out) {
  for (const Field& f : kFields) {
    const MetricValue& v = r.*f.value;
    if (v.defined || (f.needs_fixations && !m.has_fixations)) continue;
    out.push_back(m.name + ": " + f.title + tag + ": " + v.warning);
  }
}

MetricMeans means(const std::vector<MeshEvaluation>& meshes, bool area_weighted) {
  MetricMeans out;
  double se_sum = 0;
  long faces = 0;
  for (const MeshEvaluation& m : meshes) {
    const MetricReport& r = area_weighted ? m.area_weighted : m.unweighted;
    for (const Field& f : kFields) {
      if (f.needs_fixations && !m.has_fixations) continue;
      MetricMean& mean = out.*f.mean;
      const MetricValue& v = r.*f.value;
      mean.value += v.value;
      ++mean.meshes;
      if (!v.defined) ++mean.undefined;
    }
    se_sum += r.se.value * static_cast<double>(m.faces);
    faces += m.faces;
  }
  for (const Field& f : kFields) {
    MetricMean& mean = out.*f.mean;
    if (mean.meshes > 0) mean.value /= mean.meshes;
  }
  out.se_pooled = faces > 0 ? se_sum / static_cast<double>(faces) : 0.0;
  return out;
}

nlohmann::json report_json(const MetricReport& r, bool fixations) {
  nlohmann::json j = nlohmann::json::object();
  for (const Field& f : kFields) {
    if (f.needs_fixations && !fixations) continue;
    const MetricValue& v = r.*f.value;
    j[f.key] = {{"value", v.value}, {"defined", v.defined}};
  }
  return j;
}

nlohmann::json means_json(const MetricMeans& m, bool fixations) {
  nlohmann::json j = nlohmann::json::object();
  for (const Field& f : kFields) {
    if (f.needs_fixations && !fixations) continue;
    const MetricMean& v = m.*f.mean;
    j[f.key] = {{"value", v.value}, {"meshes", v.meshes}, {"undefined", v.undefined}};
  }
  j["se_pooled"] = m.se_pooled;
  return j;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

uint64_t mesh_seed(uint64_t seed, const std::string& name) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  for (unsigned char c : name) {
    h ^= c;
    h *= 1099511628211ull;
  }
  // splitmix64 finaliser of seed ^ hash, so nearby seeds give unrelated streams.
  uint64_t z = seed ^ h;
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

MeshEvaluation evaluate_mesh(const std::string& name, const std::vector<float>& pred,
                             const std::vector<float>& gt, const std::vector<float>& fixations,
                             const std::vector<float>& areas, const EvaluationOptions& options) {
  MeshEvaluation m;
  m.name = name;
  m.faces = static_cast<long>(gt.size());
  m.has_fixations = !fixations.empty();
  m.has_areas = !areas.empty();
  if (pred.size() != gt.size()) {
    throw InvalidInputError(name + ": the prediction has " + std::to_string(pred.size()) +
                            " values but the ground truth " + std::to_string(gt.size()) +
                            "; both need one value per face");
  }
  if (m.has_fixations && fixations.size() != gt.size()) {
    throw InvalidInputError(name + ": the fixation map has " + std::to_string(fixations.size()) +
                            " values but the ground truth " + std::to_string(gt.size()) +
                            "; it needs one value per face");
  }
  if (m.has_areas && areas.size() != gt.size()) {
    throw InvalidInputError(name + ": the mesh has " + std::to_string(areas.size()) +
                            " faces but the ground truth " + std::to_string(gt.size()) +
                            " values; the CSVs must have one line per face of this mesh");
  }
  AucOptions auc;
  auc.seed = mesh_seed(options.seed, name);
  auc.splits = options.borji_splits;
  auc.python_off_by_one = options.python_off_by_one;
  try {
    m.unweighted = compute_metrics(pred, gt, fixations, {}, auc);
    if (m.has_areas) m.area_weighted = compute_metrics(pred, gt, fixations, areas, auc);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(name + ": " + e.what());
  }
  add_warnings(m, m.unweighted, "", m.warnings);
  if (m.has_areas) add_warnings(m, m.area_weighted, " (area-weighted)", m.warnings);
  return m;
}

EvaluationSummary summarize(std::vector<MeshEvaluation> meshes, const std::string& label) {
  EvaluationSummary s;
  s.label = label;
  s.meshes = std::move(meshes);
  size_t with_areas = 0;
  for (const MeshEvaluation& m : s.meshes) {
    if (m.has_fixations) s.has_fixations = true;
    if (m.has_areas) ++with_areas;
    s.warnings.insert(s.warnings.end(), m.warnings.begin(), m.warnings.end());
  }
  if (with_areas != 0 && with_areas != s.meshes.size()) {
    throw InvalidInputError("evaluation: " + std::to_string(with_areas) + " of " +
                            std::to_string(s.meshes.size()) +
                            " meshes have face areas; give areas for all meshes or none");
  }
  s.has_areas = with_areas > 0;
  s.mean = means(s.meshes, false);
  if (s.has_areas) s.mean_area_weighted = means(s.meshes, true);
  return s;
}

nlohmann::json evaluation_json(const EvaluationSummary& s) {
  nlohmann::json j;
  j["label"] = s.label;
  j["meshes"] = nlohmann::json::array();
  for (const MeshEvaluation& m : s.meshes) {
    nlohmann::json mj = {{"name", m.name},
                         {"faces", m.faces},
                         {"has_fixations", m.has_fixations},
                         {"metrics", report_json(m.unweighted, m.has_fixations)},
                         {"warnings", m.warnings}};
    if (m.has_areas) mj["area_weighted"] = report_json(m.area_weighted, m.has_fixations);
    j["meshes"].push_back(std::move(mj));
  }
  j["mean"] = means_json(s.mean, s.has_fixations);
  if (s.has_areas) j["mean_area_weighted"] = means_json(s.mean_area_weighted, s.has_fixations);
  j["warnings"] = s.warnings;
  return j;
}

std::string markdown_table(const std::vector<EvaluationSummary>& runs, bool area_weighted) {
  bool fix = false;
  for (const EvaluationSummary& r : runs) fix = fix || r.has_fixations;
  std::string out = "| Method | CC↑ | SIM↑ | KLD↓ | SE↓ |";
  std::string rule = "|---|---:|---:|---:|---:|";
  if (fix) {
    out += " NSS↑ | AUC-J↑ | AUC-B↑ |";
    rule += "---:|---:|---:|";
  }
  out += "\n" + rule + "\n";
  for (const EvaluationSummary& r : runs) {
    const MetricMeans& m = area_weighted ? r.mean_area_weighted : r.mean;
    const bool have = !area_weighted || r.has_areas;
    auto cell = [&](double v) { return have ? fmt(" %.4f |", v) : std::string(" - |"); };
    out += "| " + (r.label.empty() ? std::string("-") : r.label) + " |";
    out += cell(m.cc.value) + cell(m.sim.value) + cell(m.kld.value) + cell(m.se_pooled);
    if (fix) {
      if (r.has_fixations) {
        out += cell(m.nss.value) + cell(m.auc_judd.value) + cell(m.auc_borji.value);
      } else {
        out += " - | - | - |";
      }
    }
    out += "\n";
  }
  return out;
}

std::string text_table(const EvaluationSummary& s) {
  size_t w = 4;
  for (const MeshEvaluation& m : s.meshes) w = std::max(w, m.name.size());
  w = std::max<size_t>(w, 16);
  const int width = static_cast<int>(w);
  std::string out;
  char buf[256];
  auto header = [&](const char* title) {
    std::snprintf(buf, sizeof buf, "%-*s %7s %8s %8s %8s %8s", width, title, "faces", "CC", "SIM",
                  "KLD", "SE");
    out += buf;
    if (s.has_fixations) {
      std::snprintf(buf, sizeof buf, " %8s %8s %8s", "NSS", "AUC-J", "AUC-B");
      out += buf;
    }
    out += "\n";
  };
  auto row = [&](const std::string& name, long faces, const MetricReport& r, bool fixations) {
    std::snprintf(buf, sizeof buf, "%-*s %7ld %8.4f %8.4f %8.4f %8.5f", width, name.c_str(), faces,
                  r.cc.value, r.sim.value, r.kld.value, r.se.value);
    out += buf;
    if (s.has_fixations) {
      if (fixations) {
        std::snprintf(buf, sizeof buf, " %8.4f %8.4f %8.4f", r.nss.value, r.auc_judd.value,
                      r.auc_borji.value);
      } else {
        std::snprintf(buf, sizeof buf, " %8s %8s %8s", "-", "-", "-");
      }
      out += buf;
    }
    out += "\n";
  };
  auto block = [&](const char* title, bool weighted) {
    header(title);
    long faces = 0;
    for (const MeshEvaluation& m : s.meshes) {
      row(m.name, m.faces, weighted ? m.area_weighted : m.unweighted, m.has_fixations);
      faces += m.faces;
    }
    const MetricMeans& mm = weighted ? s.mean_area_weighted : s.mean;
    MetricReport mean;
    mean.cc.value = mm.cc.value;
    mean.sim.value = mm.sim.value;
    mean.kld.value = mm.kld.value;
    mean.se.value = mm.se.value;
    mean.nss.value = mm.nss.value;
    mean.auc_judd.value = mm.auc_judd.value;
    mean.auc_borji.value = mm.auc_borji.value;
    row("mean (" + std::to_string(s.meshes.size()) + " meshes)", faces, mean, s.has_fixations);
    std::snprintf(buf, sizeof buf, "pooled SE (all faces): %.6f\n", mm.se_pooled);
    out += buf;
  };
  block("mesh", false);
  if (s.has_areas) {
    out += "\n";
    block("area-weighted", true);
  }
  return out;
}

}  // namespace texsal
