#include "caustic/optimize/objective.h"

#include "caustic/base/error.h"

namespace caustic {

Image scaleTargetToFlux(const Image& relative, double fluxW, double pixelAreaMm2) {
    const double total = relative.sum();
    CAUSTIC_CHECK(total > 0);
    Image t = relative;
    const double k = fluxW / (total * pixelAreaMm2);
    for (double& v : t.pixels) v *= k;
    return t;
}

Objective::Objective(Renderer& renderer, Image target)
    : renderer_(renderer), target_(std::move(target)) {
    CAUSTIC_CHECK_EQ(target_.width, renderer_.scene().receiver.width);
    CAUSTIC_CHECK_EQ(target_.height, renderer_.scene().receiver.height);
}

void Objective::evaluateBatch(const double* heights, int batch, double* mse) {
    renderer_.mse(heights, batch, target_.pixels.data(), mse);
}

}  // namespace caustic
