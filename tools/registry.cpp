// The one table of subcommands. Adding a verb = one file tools/<group>_<verb>.cpp (learner verbs:
// tools/learn/<group>_<verb>.cpp) defining `int <group>_<verb>(int, char**)` + one declaration and
// one row here. This file is compiled into both executables (tools/CMakeLists.txt): `timclr`
// holds the data verbs and the study and starts without libtorch; `timclr-learn` holds every verb, the learner
// verbs included. A learner verb's row (LEARN_VERB) points at its function in timclr-learn and is
// nullptr in timclr, whose main runs timclr-learn for it. A TIMCLR_DEPLOY_ONLY build's `timclr`
// (TIMCLR_HAS_DEPLOY) holds `detect` alone.
#include "tools/command.hpp"

#ifdef TIMCLR_LEARN_EXECUTABLE
#define LEARN_VERB(fn) fn
#else
#define LEARN_VERB(fn) nullptr
#endif

namespace timclr::cli {

int synth_ntu(int, char**);
int synth_people(int, char**);
int ntu_index(int, char**);
int sequences_index(int, char**);
int synth_sequences(int, char**);
int ntu_register(int, char**);
int video_probe(int, char**);
int video_frame(int, char**);
int shards_preview(int, char**);
int pairs_build(int, char**), pairs_merge(int, char**), pairs_dump(int, char**), shards_verify(int, char**),
    shards_inspect(int, char**);
int synth_ma(int, char**), synth_iod(int, char**), synth_voc(int, char**), synth_yolo(int, char**),
    synth_coco(int, char**), labels_import(int, char**), labels_relabel(int, char**), labels_split(int, char**),
    labels_merge(int, char**), labels_stats(int, char**), labels_export(int, char**), labels_draw(int, char**),
    labels_shards(int, char**);
int eval_coco(int, char**);
int study_run(int, char**), study_report(int, char**);
#ifdef TIMCLR_HAS_LEARN
int learn_info(int, char**), learn_options(int, char**), learn_check(int, char**), pretrain(int, char**),
    pretrain_export(int, char**), pretrain_eval(int, char**);
int finetune(int, char**), finetune_anchors(int, char**), finetune_export(int, char**), eval_model(int, char**),
    detect(int, char**), bench_detector(int, char**);
#elif defined(TIMCLR_HAS_DEPLOY)
int detect(int, char**);  // a TIMCLR_DEPLOY_ONLY build: the deploy API's OpenCV DNN backend alone
#endif

const std::vector<Group>& groups() {
  static const std::vector<Group> table = {
#ifndef TIMCLR_HAS_DEPLOY  // a TIMCLR_DEPLOY_ONLY build has `detect` alone
      {"synth", "generate synthetic datasets in the exact release formats"},
      {"ntu", "NTU RGB+D: catalog, splits, RGB-depth registration"},
      {"sequences", "your own RGB-D sequences (frame folders, videos, TUM RGB-D) as a pair-cache source"},
      {"video", "inspect what the decoder sees"},
      {"pairs", "build pair-shard caches for TimCLR"},
      {"shards", "verify, inspect and preview shard caches"},
      {"labels", "import, relabel, split and export detection datasets"},
#endif
#ifdef TIMCLR_HAS_LEARN
      {"pretrain", "TimCLR / MoCo v3 / SimCLR / Barlow Twins pretraining on pair shards (libtorch)"},
      {"finetune", "MYOLOv4 RGB-D detector training on detection shards (libtorch)"},
      {"detect", "find people in RGB-D images with a trained detector (libtorch, or OpenCV DNN on ONNX)"},
      {"bench", "speed and memory of the learners (libtorch)"},
      {"learn", "training runtime (libtorch)"},
#elif defined(TIMCLR_HAS_DEPLOY)
      {"detect", "find people in RGB-D images with an ONNX detector export (OpenCV DNN)"},
#endif
#ifndef TIMCLR_HAS_DEPLOY
      {"eval", "score detections: COCO AP/AR with pycocotools' rules"},
      {"study", "run a study (arms x seeds of pretrain + finetune + eval) and report it with error bars"},
#endif
  };
  return table;
}

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
#ifndef TIMCLR_HAS_DEPLOY
      {"synth", "ntu", "write a synthetic NTU RGB+D tree (RGB video, 16-bit depth, skeletons)", synth_ntu},
      {"ntu", "index", "catalog a release root: frame counts, usable range, defects, splits", ntu_index},
      {"ntu", "register", "fit the depth-to-colour map of each setup+camera from skeleton joints", ntu_register},
      {"sequences", "index", "catalog RGB-D sequences in any layout for pairs build --sequences", sequences_index},
      {"synth", "sequences", "write synthetic non-NTU RGB-D sequences (frames, video or TUM layout)", synth_sequences},
      {"video", "probe", "container, codec, frame count by decoding, keyframes, index check", video_probe},
      {"video", "frame", "write the decoded frame N as PNG (optionally scaled)", video_frame},
      {"pairs", "build", "plan Δt pairs, decode each video once, write HDF5 pair shards (resumable)", pairs_build},
      {"pairs", "merge", "join the caches of --worker I --workers N builds into one", pairs_merge},
      {"pairs", "dump", "write one pair as raw arrays + JSON, as the C++ reader sees it", pairs_dump},
      {"shards", "verify", "check a pair cache: checksums, layout, counts (exit 0 only if all check)", shards_verify},
      {"shards", "inspect", "summary table of a pair cache: shards, pairs, bytes, parameters, defects", shards_inspect},
      {"shards", "preview", "contact sheet PNG: both frames, colour-mapped depth, two augmented views per pair",
       shards_preview},
      {"synth", "ma", "write a Mobility Aids (MA) fixture: OpenCV YAML, 16-bit depth, ImageSets", synth_ma},
      {"synth", "iod", "write an InOutDoor (IOD) fixture: full-HD box coordinates, seq0..3", synth_iod},
      {"synth", "voc", "write a USAR-like body-part fixture as Pascal VOC XML", synth_voc},
      {"synth", "yolo", "write a USAR-like body-part fixture as YOLO txt", synth_yolo},
      {"synth", "coco", "write a USAR-like body-part fixture as COCO JSON", synth_coco},
      {"synth", "people", "write the hard RGB-D people set (occlusion, light, pose, aids, distractors, depth defects)",
       synth_people},
      {"labels", "import", "read an MA / IOD / VOC / YOLO / COCO tree into one dataset.json", labels_import},
      {"labels", "relabel", "map classes (many-to-one, rename, drop; presets ma-person, usar-body-parts)",
       labels_relabel},
      {"labels", "split", "group-aware deterministic train/test split, optionally stratified", labels_split},
      {"labels", "merge", "join several datasets into one", labels_merge},
      {"labels", "stats", "images, boxes per class, box sizes, per split and test set", labels_stats},
      {"labels", "export", "write COCO JSON or YOLO txt (optionally one split / test set)", labels_export},
      {"labels", "draw", "contact sheet: boxes on RGB and colour-mapped depth", labels_draw},
      {"labels", "shards", "letterboxed RGB + depth + boxes of one split as HDF5 detection shards", labels_shards},
      {"eval", "coco", "score a COCO results JSON against a COCO ground truth (pycocotools' 12 numbers)", eval_coco},
      {"study", "run", "every step of a study (resumable, shared steps once), then its report", study_run},
      {"study", "report", "AP per arm and factor, bootstrap intervals, rank tests, charts", study_report},
#endif
#ifdef TIMCLR_HAS_LEARN
      {"pretrain", "", "train a learner on a pair cache (see --list-learners)", LEARN_VERB(pretrain)},
      {"pretrain", "export", "the run's encoder as a state dict Python's torch.load reads",
       LEARN_VERB(pretrain_export)},
      {"pretrain", "eval", "pair retrieval on held-out videos, trained vs random encoder", LEARN_VERB(pretrain_eval)},
      {"finetune", "", "train MYOLOv4 on detection shards (--init a pretrain export)", LEARN_VERB(finetune)},
      {"finetune", "anchors", "k-means anchors (IoU distance) of a shard folder's boxes", LEARN_VERB(finetune_anchors)},
      {"finetune", "export", "the detector's EMA weights as a state dict Python's torch.load reads",
       LEARN_VERB(finetune_export)},
      {"eval", "", "score a trained detector (--model RUN_DIR) on shards or a dataset.json", LEARN_VERB(eval_model)},
      {"detect", "", "detections of one image (PNG + JSON) or a folder (COCO results JSON)", LEARN_VERB(detect)},
      {"bench", "detector", "MYOLOv4 images/s, latency p50/p99 and peak RSS at batch 1 and 8",
       LEARN_VERB(bench_detector)},
      {"learn", "info", "libtorch version, threads and devices", LEARN_VERB(learn_info)},
      {"learn", "options", "every job verb's declared options as JSON (what study plans are checked against)",
       LEARN_VERB(learn_options)},
      {"learn", "check", "command lines checked as their verbs parse them, nothing run (JSON in, JSON out)",
       LEARN_VERB(learn_check)},
#elif defined(TIMCLR_HAS_DEPLOY)
      {"detect", "", "detections of one image (PNG + JSON) or a folder (COCO results JSON), ONNX exports", detect},
#endif
  };
  return table;
}

}  // namespace timclr::cli
