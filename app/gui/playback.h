#pragma once
// Playback: one reusable clock for the window's animations (the ICP replay, the ablation): play,
// pause, scrub, speed, step. It knows nothing of what it animates: its owner maps time() to a
// frame (an ICP iterate, a laser pass). GL-free, tested without a window.

#include <string>

namespace crownprep::gui {

class Playback {
  public:
    /// Starts from 0: `duration_s` of animation at speed 1, owned by `owner` (a tool key).
    void start(std::string owner, double duration_s, double speed = 1.0);
    /// Advances by `dt_s` × speed while playing; stops at the end (playing() false, time() at
    /// the end) unless looping.
    void update(double dt_s);
    void pause() { playing_ = false; }
    void resume();
    /// Moves to `t_s` (clamped to [0, duration]); keeps playing or paused.
    void seek(double t_s);
    /// Ends the animation: active() false.
    void stop();
    void set_speed(double speed) { speed_ = speed > 0 ? speed : speed_; }
    void set_loop(bool loop) { loop_ = loop; }

    bool active() const { return active_; }    ///< started and not stopped
    bool playing() const { return active_ && playing_; }
    bool finished() const { return active_ && time_ >= duration_; }
    double time() const { return time_; }
    double duration() const { return duration_; }
    double speed() const { return speed_; }
    /// time / duration in [0, 1].
    double fraction() const { return duration_ > 0 ? time_ / duration_ : 1.0; }
    /// The frame of `frames` equal steps that time() falls in: 0..frames-1.
    int frame(int frames) const;
    const std::string& owner() const { return owner_; }
    bool owned_by(const std::string& key) const { return active_ && owner_ == key; }

  private:
    std::string owner_;
    double duration_ = 0, time_ = 0, speed_ = 1;
    bool active_ = false, playing_ = false, loop_ = false;
};

}  // namespace crownprep::gui
