#include "liblearn/io/state_dict.hpp"

#include <torch/serialize.h>

#include <algorithm>
#include <set>
#include <sstream>

#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "liblearn/io/pickle.hpp"

namespace timclr::learn {

namespace {

using pickle::Value;

std::string shape(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

// The tensors and metadata of one dict value.
StateDict collect_dict(const Value& dict, const std::string& name) {
  StateDict out;
  for (const auto& [k, v] : dict.entries) {
    if (k->kind != Value::Kind::string) continue;
    if (v->kind == Value::Kind::tensor) {
      out.tensors[k->s] = v->tensor.contiguous();
    } else {
      out.metadata[k->s] = pickle::to_json(*v, name);
    }
  }
  if (out.metadata.contains("__metadata__")) out.metadata = out.metadata["__metadata__"];
  return out;
}

bool holds_tensors(const Value& v) {
  if (v.kind != Value::Kind::dict) return false;
  for (const auto& [k, val] : v.entries)
    if (val->kind == Value::Kind::tensor) return true;
  return false;
}

}  // namespace

StateDict read_state_dict(const std::filesystem::path& file) {
  StateDict out;
  pickle::read_archive(file, [&](const Value& root) {
    out = collect_dict(root, file.string());
    if (!out.tensors.empty()) return;
    // Wrappers that training scripts write: {'state_dict': {...}, 'epoch': ...} and the like.
    for (const auto* key : {"state_dict", "model_state_dict", "model", "net", "weights"}) {
      for (const auto& [k, v] : root.entries) {
        if (k->kind != Value::Kind::string || k->s != key || !holds_tensors(*v)) continue;
        auto inner = collect_dict(*v, file.string());
        out.tensors = std::move(inner.tensors);
        out.notes.push_back(std::string("took the tensors of its '") + key + "' entry (a training checkpoint)");
        return;
      }
    }
  });
  // DataParallel / DistributedDataParallel save every name under "module.".
  if (!out.tensors.empty() && std::all_of(out.tensors.begin(), out.tensors.end(),
                                          [](const auto& e) { return e.first.rfind("module.", 0) == 0; })) {
    std::map<std::string, torch::Tensor> stripped;
    for (auto& [k, t] : out.tensors) stripped[k.substr(7)] = t;
    out.tensors = std::move(stripped);
    out.notes.push_back("stripped the 'module.' prefix of every name (saved from DataParallel / DDP)");
  }
  return out;
}

TensorTree read_tensor_tree(const std::filesystem::path& file) {
  TensorTree out;
  pickle::read_archive(file, [&](const Value& root) {
    for (const auto& [k, v] : root.entries) {
      if (k->kind != Value::Kind::string) continue;
      if (v->kind == Value::Kind::dict && (holds_tensors(*v) || v->entries.empty()))
        out.dicts[k->s] = collect_dict(*v, file.string()).tensors;
      else
        out.metadata[k->s] = pickle::to_json(*v, file.string());
    }
  });
  return out;
}

void write_state_dict(const std::filesystem::path& file, const StateDict& dict) {
  c10::impl::GenericDict out(c10::StringType::get(), c10::AnyType::get());
  for (const auto& [name, tensor] : dict.tensors) out.insert(name, tensor.detach().to(torch::kCPU).contiguous());
  if (!dict.metadata.empty()) out.insert("__metadata__", pickle::to_ivalue(dict.metadata));
  const std::vector<char> bytes = torch::pickle_save(out);
  write_file_atomic(file, std::string(bytes.begin(), bytes.end()));
}

std::map<std::string, torch::Tensor> named_state(const torch::nn::Module& module, const std::string& prefix) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : module.named_parameters(true))
    if (p.key().rfind(prefix, 0) == 0) out[p.key()] = p.value();
  for (const auto& b : module.named_buffers(true))
    if (b.key().rfind(prefix, 0) == 0) out[b.key()] = b.value();
  return out;
}

LoadReport load_into(torch::nn::Module& module, const StateDict& dict, const std::string& from_prefix,
                     const std::string& to_prefix, bool average_input_channels) {
  LoadReport report;
  auto targets = named_state(module, to_prefix);
  torch::NoGradGuard no_grad;
  std::set<std::string> used;
  for (const auto& [name, source] : dict.tensors) {
    if (name.rfind(from_prefix, 0) != 0) continue;
    const std::string target_name = to_prefix + name.substr(from_prefix.size());
    auto target = targets.find(target_name);
    if (target == targets.end()) {
      report.skipped.push_back(name);
      continue;
    }
    used.insert(target_name);
    auto& dst = target->second;
    if (source.sizes() == dst.sizes()) {
      dst.copy_(source.to(dst.dtype()));
      report.loaded.push_back(target_name);
    } else if (average_input_channels && source.dim() == 4 && dst.dim() == 4 && source.size(0) == dst.size(0) &&
               source.size(2) == dst.size(2) && source.size(3) == dst.size(3) && dst.size(1) == 1) {
      dst.copy_(source.to(dst.dtype()).mean(1, /*keepdim=*/true));
      report.adapted.push_back(target_name + " (averaged over " + std::to_string(source.size(1)) + " input channels)");
    } else {
      report.mismatched.push_back(target_name + ": file " + shape(source) + " vs model " + shape(dst));
    }
  }
  for (const auto& [name, _] : targets)
    if (!used.count(name)) report.missing.push_back(name);
  return report;
}

LoadReport load_branch(torch::nn::Module& module, const StateDict& dict, const std::string& source,
                       const Branch& branch, std::ostream& log, const std::string& hint) {
  const auto module_state = named_state(module);
  const auto has = [](const auto& names, const std::string& prefix) {
    for (const auto& [name, _] : names)
      if (name.rfind(prefix, 0) == 0) return true;
    return false;
  };
  LoadReport total;
  for (const auto& prefix : branch.prefixes) {
    if (!has(module_state, prefix)) continue;
    std::string from = prefix;
    if (!has(dict.tensors, prefix)) {
      if ((prefix == "rgb." || prefix == "depth.") && dict.tensors.count("conv1.weight")) {
        from = "";  // torchvision's names
      } else if (prefix == "depth." && dict.tensors.count("rgb.conv1.weight")) {
        // An RGB-only export given for the depth branch: its RGB trunk is what the user asked
        // for there (ColorJet depth takes RGB weights as they are; raw depth takes conv1
        // averaged over the colour channels, as from a torchvision file).
        from = "rgb.";
        log << source << ": no depth.* tensors; its RGB trunk initialises the depth branch\n";
      } else {
        continue;
      }
    }
    const auto r = load_into(module, dict, from, prefix, prefix == "depth.");
    using List = std::vector<std::string> LoadReport::*;
    for (List list : {&LoadReport::loaded, &LoadReport::adapted, &LoadReport::skipped, &LoadReport::missing,
                      &LoadReport::mismatched})
      (total.*list).insert((total.*list).end(), (r.*list).begin(), (r.*list).end());
  }
  log << "init " << branch.name << " from " << source << ": " << total.summary() << "\n";
  for (const auto& a : total.adapted) log << "  adapted " << a << "\n";
  if (!total.skipped.empty())
    log << "  skipped " << total.skipped.size() << " tensors the model does not use (e.g. " << total.skipped.front()
        << ")\n";
  for (const auto& m : total.missing) log << "  new " << m << "\n";
  if (!total.mismatched.empty()) {
    std::string all;
    for (const auto& m : total.mismatched) all += "\n  " + m;
    throw DataError(source + ": " + std::to_string(total.mismatched.size()) + " tensors of the " + branch.name +
                    " branch do not fit the model (" + hint + "):" + all);
  }
  if (total.loaded.empty() && total.adapted.empty())
    throw DataError(
        source + ": nothing for the " + branch.name + " branch (no " + branch.prefixes.front() + "* tensors" +
        (branch.name == "rgb" || branch.name == "depth" ? " and not a torchvision ResNet-18 file" : "") + ")");
  return total;
}

std::string LoadReport::summary() const {
  std::ostringstream s;
  s << loaded.size() << " loaded, " << adapted.size() << " adapted, " << skipped.size() << " skipped, "
    << missing.size() << " missing (kept as initialised), " << mismatched.size() << " shape-mismatched";
  return s.str();
}

}  // namespace timclr::learn
