// mspipe's semantic label set: the thesis's Table 7.1 ("Semantic Scene Color
// Encoding", ids 0-13, the structures of a prostatectomy scene), then the
// structures of the real cholecystectomy datasets (ids 14 on). One id, name
// and BGR colour per structure. Used by the synthetic endoscope's ground truth,
// by segmentation (a network's label table names these labels) and by maps.
//
// The thesis names the colours only ("Magenta", "Dark Teal", ...); the BGR
// values below are the usual values of those colour names. Ids follow the
// table's order, from 0 (background) on.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mspipe/payloads/label_image.hpp"

namespace mspipe {

/// The label set as a label table: label id i is element i.
inline const std::vector<LabelInfo>& surgical_labels() {
  static const std::vector<LabelInfo> table = {
      {0, "background", cv::Vec3b(0, 0, 0)},          // Black: background (the rectum too)
      {1, "instrument", cv::Vec3b(0, 255, 0)},        // Green: da Vinci tools
      {2, "saras_instrument", cv::Vec3b(255, 0, 0)},  // Blue: SARAS tools
      {3, "pelvic_bone", cv::Vec3b(128, 0, 128)},     // Purple
      {4, "pelvic_floor", cv::Vec3b(128, 128, 0)},    // Teal: pelvic floor muscle
      {5, "fat", cv::Vec3b(128, 128, 128)},           // Grey: anterior prostatic fat
      {6, "vas_deferens", cv::Vec3b(0, 0, 255)},      // Red: vas deferens and seminal vesicles
      {7, "ureter", cv::Vec3b(0, 215, 255)},          // Gold
      {8, "catheter", cv::Vec3b(80, 0, 80)},          // Dark purple
      {9, "bladder", cv::Vec3b(255, 0, 255)},         // Magenta
      {10, "bladder_neck", cv::Vec3b(80, 80, 0)},     // Dark teal
      {11, "prostate", cv::Vec3b(19, 69, 139)},       // Brown
      {12, "prostate_neck", cv::Vec3b(0, 100, 0)},    // Dark green
      {13, "urethra", cv::Vec3b(0, 255, 102)},        // Bright green
      // Beyond Table 7.1: the structures of the real cholecystectomy datasets
      // (Endoscapes2023, CholecSeg8k) that the thesis's table has no name for.
      {14, "cystic_plate", cv::Vec3b(180, 130, 70)},        // Steel blue
      {15, "calot_triangle", cv::Vec3b(0, 165, 255)},       // Orange
      {16, "cystic_artery", cv::Vec3b(60, 20, 220)},        // Crimson
      {17, "cystic_duct", cv::Vec3b(255, 255, 0)},          // Cyan
      {18, "gallbladder", cv::Vec3b(0, 255, 255)},          // Yellow
      {19, "liver", cv::Vec3b(30, 105, 210)},               // Chocolate
      {20, "abdominal_wall", cv::Vec3b(203, 192, 255)},     // Pink
      {21, "gi_tract", cv::Vec3b(0, 128, 128)},             // Olive
      {22, "connective_tissue", cv::Vec3b(230, 216, 173)},  // Light blue
      {23, "blood", cv::Vec3b(0, 0, 139)},                  // Dark red
      {24, "hepatic_vein", cv::Vec3b(139, 0, 0)},           // Navy
      {25, "liver_ligament", cv::Vec3b(238, 130, 238)},     // Violet
  };
  return table;
}

/// The id of the label called `name`, or -1 when the table has none.
inline int surgical_label_id(const std::string& name) {
  for (const LabelInfo& l : surgical_labels())
    if (l.name == name) return l.id;
  return -1;
}

/// The name of label `id` (e.g. for metric names), or "label_<id>" beyond the table.
inline std::string surgical_label_name(int id) {
  const std::vector<LabelInfo>& table = surgical_labels();
  if (id >= 0 && id < static_cast<int>(table.size())) return table[static_cast<std::size_t>(id)].name;
  return "label_" + std::to_string(id);
}

/// The label names indexed by id (for TriangleMesh::label_names).
inline std::vector<std::string> surgical_label_names() {
  std::vector<std::string> names;
  for (const LabelInfo& l : surgical_labels()) names.push_back(l.name);
  return names;
}

}  // namespace mspipe
