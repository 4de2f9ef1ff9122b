#include "sdmvs/io/middlebury.h"

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "util/token_stream.h"

namespace sdmvs {

Model ReadMiddleburyModel(const std::string& par_file, const std::string& image_dir) {
  text::TokenStream in(par_file);
  const int64_t count = in.NextInt("the number of views", 1, 1 << 24);
  Model model;
  for (int64_t i = 0; i < count; ++i) {
    const int line = in.Line();
    View view;
    view.name = in.Next("an image name");
    Camera& c = view.camera;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) c.K(r, k) = in.NextDouble("K value");
    }
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) c.R(r, k) = in.NextDouble("R value");
    }
    for (int k = 0; k < 3; ++k) c.t[k] = in.NextDouble("t value");
    if (model.FindView(view.name) >= 0) in.FailAt(line, "image '" + view.name + "' is listed twice");
    view.path = image_dir.empty() ? view.name : image_dir + "/" + view.name;
    ReadImageSize(view.path, &c.width, &c.height);
    c.Check(par_file + " line " + std::to_string(line) + " (" + view.name + ")");
    model.views.push_back(view);
  }
  if (!in.AtEnd()) in.Fail("unexpected data after " + std::to_string(count) + " views ('" + in.Peek() + "')");
  return model;
}

}  // namespace sdmvs
