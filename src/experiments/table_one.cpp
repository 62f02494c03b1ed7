#include "pickahead/experiments/table_one.hpp"

#include <map>
#include <sstream>

namespace pickahead {

const std::vector<TableOneRow>& table_one_rows() {
  static const std::vector<TableOneRow> rows = {
      {"random", "Random", false, "", "--policy random", PaperFigure{0.13, 0.04, 66, 20}},
      {"heuristic", "Heuristic", false, "", "--policy heuristic", PaperFigure{0.80, 0, 324, 0}},
      {"single", "Single", false, "", "--policy single --model {m}", PaperFigure{0.97, 0.02, 384, 10}},
      {"single-prediction", "Single, Prediction", false, "single", "--policy single --model {m} --transition {t}",
       PaperFigure{0.94, 0.02, 492, 14}},
      {"multiple", "Multiple", false, "", "--policy multiple --model {mm}", PaperFigure{0.96, 0.02, 612, 29}},
      {"multiple-prediction", "Multiple, Prediction", false, "multiple", "--policy multiple --model {mm} --transition {t}",
       PaperFigure{0.94, 0.02, 702, 14}},
      {"single-prediction-alpha0", "α = 0", true, "single", "--policy single --model {m} --transition {t} --alpha 0", {}},
      {"single-prediction-alpha16", "α = 16", true, "single", "--policy single --model {m} --transition {t} --alpha 16", {}},
      {"single-prediction-no-reimage", "no new image after a failed blind grasp", true, "single",
       "--policy single --model {m} --transition {t} --image-after-failed-blind-grasp false", {}},
      {"single-prediction-K2", "fixed horizon K = 2 (no σ_image²)", true, "single",
       "--policy single --model {m} --transition {t} --horizon 2", {}},
      {"single-prediction-K3", "K = 3", true, "single", "--policy single --model {m} --transition {t} --horizon 3", {}},
      {"single-prediction-K5", "K = 5", true, "single", "--policy single --model {m} --transition {t} --horizon 5", {}},
      {"single-pix2pix-K3", "Pix2Pix as T, K = 3", true, "single",
       "--policy single --model {m} --transition {pix2pix} --horizon 3", {}},
      {"single-vae-K3", "VAE as T, K = 3", true, "single", "--policy single --model {m} --transition {vae} --horizon 3", {}},
      {"single-removed-K3", "\"object removed\", K = 3", true, "single",
       "--policy single --model {m} --transition removed --horizon 3", {}},
      {"single-nothing-K3", "\"nothing changes\", K = 3", true, "single",
       "--policy single --model {m} --transition nothing --horizon 3", {}},
  };
  return rows;
}

std::vector<std::string> table_one_run_words(const TableOneRow& row, const TableOneModels& models) {
  const std::map<std::string, std::string> values = {{"{m}", models.manipulation}, {"{mm}", models.multiple_manipulation},
                                                     {"{t}", models.transition},   {"{pix2pix}", models.pix2pix},
                                                     {"{vae}", models.vae}};
  std::vector<std::string> words;
  std::istringstream in(row.arguments);
  for (std::string word; in >> word;) {
    const auto it = values.find(word);
    words.push_back(it == values.end() ? word : it->second);
  }
  return words;
}

}  // namespace pickahead
