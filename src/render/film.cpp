#include "film.h"

namespace gk {

Film::Film(int w, int h, bool keep_deep)
    : width(w), height(h), rgba(size_t(w) * h * 4, 0.0f), direct(size_t(w) * h, RGB(0)),
      indirect(size_t(w) * h, RGB(0)), mask(size_t(w) * h, 0.0f),
      depth(size_t(w) * h, 0.0f), gradient(size_t(w) * h, Vec3(0)),
      variance(size_t(w) * h, RGB(0)), indirect_variance(size_t(w) * h, RGB(0))
{
    if (keep_deep) deep.resize(size_t(w) * h);
}

} // namespace gk
