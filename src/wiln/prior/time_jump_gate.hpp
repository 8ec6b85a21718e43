#pragma once
// Guard of one sensor stream against a single mis-stamped message (report §3.1's IMU and wheel streams). Without
// it, one sample stamped far in the future is accepted as the stream's newest, and every correct sample after it
// is "out of order": the IMU prior stops for good, or the wheel speed of the bad sample is held for as long as
// its stamp is ahead. A sample more than `max_jump` after the previous accepted one is therefore held back, and
// the next sample decides: one stamped after it confirms a real gap (the held one passes, and the new one is
// judged against it); one stamped before it shows it was a glitch, which is dropped (the caller warns).
#include <optional>

namespace wiln::prior {

enum class JumpVerdict { Pass, Held, ConfirmedGap, DroppedGlitch };

template <class Sample>
class TimeJumpGate {
 public:
  using Verdict = JumpVerdict;

  explicit TimeJumpGate(double max_jump) : max_jump_(max_jump) {}

  // `last`: the time of the last sample the consumer accepted (nullopt before the first). `pass(sample)` is called
  // for every sample to use now, in time order: none (held), the sample, or the held one and then the sample.
  template <class Pass>
  Verdict push(const Sample& s, std::optional<double> last, Pass&& pass) {
    Verdict v = Verdict::Pass;
    if (held_) {
      if (s.t > held_->t) {  // the stream goes on after it: the jump was real (however far this one jumps again)
        const Sample h = *held_;
        held_.reset();
        pass(h);
        last = h.t;
        v = Verdict::ConfirmedGap;
      } else {  // the stream goes on from before it: its stamp was wrong
        glitch_ = held_->t;
        held_.reset();
        v = Verdict::DroppedGlitch;
      }
    }
    if (last && s.t - *last > max_jump_) {
      held_ = s;
      return v == Verdict::Pass ? Verdict::Held : v;
    }
    pass(s);
    return v;
  }

  // The end of the stream: a sample still held cannot be judged any more; it is passed on (a real last sample is
  // kept, a glitch at the very end costs nothing).
  template <class Pass>
  void flush(Pass&& pass) {
    if (held_) pass(*held_);
    held_.reset();
  }

  std::optional<double> held_time() const { return held_ ? std::optional<double>(held_->t) : std::nullopt; }
  std::optional<double> last_glitch() const { return glitch_; }  // time of the last dropped sample
  double max_jump() const { return max_jump_; }

 private:
  double max_jump_;
  std::optional<Sample> held_;
  std::optional<double> glitch_;
};

}  // namespace wiln::prior
