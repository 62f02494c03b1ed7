#pragma once
// Table I of the paper as data: each row of `experiment box-and-blocks` (its name, its label, what its
// paired gain is measured against, the `pickahead run` arguments that make it) beside the paper's
// figures on the real robot. LibTorch-free.

#include <optional>
#include <string>
#include <vector>

namespace pickahead {

// The paper's Table I (real robot): grasp rate and PPH with their standard errors where it gives them.
struct PaperFigure {
  double grasp_rate, grasp_rate_stderr, pph, pph_stderr;
};

struct TableOneRow {
  const char* name;
  const char* label;
  bool ablation;
  const char* against;  // the row its paired gain is measured against; "" for none
  // `run` arguments; {m}: the single-object M, {mm}: the M of `multiple`, {t}: T, {pix2pix}, {vae}: the
  // other transition models.
  const char* arguments;
  std::optional<PaperFigure> paper;
};

// The main rows (the paper's), then the ablations of picking without looking.
const std::vector<TableOneRow>& table_one_rows();

// The models the rows' placeholders stand for.
struct TableOneModels {
  std::string manipulation, multiple_manipulation, transition, pix2pix, vae;
};
// `row`'s `run` arguments with the placeholders replaced, word by word.
std::vector<std::string> table_one_run_words(const TableOneRow& row, const TableOneModels& models);

}  // namespace pickahead
