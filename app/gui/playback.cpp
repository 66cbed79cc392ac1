#include "app/gui/playback.h"

#include <algorithm>
#include <cmath>

namespace crownprep::gui {

void Playback::start(std::string owner, double duration_s, double speed) {
    owner_ = std::move(owner);
    duration_ = std::max(duration_s, 0.0);
    speed_ = speed > 0 ? speed : 1.0;
    time_ = 0;
    active_ = true;
    playing_ = true;
}

void Playback::update(double dt_s) {
    if (!playing() || !(dt_s > 0)) return;
    time_ += dt_s * speed_;
    if (time_ >= duration_) {
        if (loop_ && duration_ > 0) {
            time_ = std::fmod(time_, duration_);
        } else {
            time_ = duration_;
            playing_ = false;
        }
    }
}

void Playback::resume() {
    if (!active_) return;
    if (time_ >= duration_) time_ = 0;
    playing_ = true;
}

void Playback::seek(double t_s) { time_ = std::clamp(t_s, 0.0, duration_); }

void Playback::stop() {
    active_ = false;
    playing_ = false;
}

int Playback::frame(int frames) const {
    if (frames <= 0) return 0;
    const int f = static_cast<int>(std::floor(fraction() * frames));
    return std::clamp(f, 0, frames - 1);
}

}  // namespace crownprep::gui
