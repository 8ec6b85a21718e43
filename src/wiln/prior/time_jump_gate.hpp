#pragma once
// Guard of one sensor stream against a single mis-stamped message (report §3.1's IMU and wheel streams). Without
// it, one sample stamped far in the future is accepted as the stream's newest, and every correct sample after it
// is "out of order": the IMU prior stops for good, or the wheel speed of the bad sample is held for as long as
// its stamp is ahead. A sample more than `max_jump` after the previous accepted one is therefore held back, and
// the next sample decides: one that continues from it (later, within max_jump) confirms a real gap, and both
// pass; any other shows it was a glitch, which is dropped (the caller warns), and the new one is judged like any
// sample. (Two far-future stamps in a row are thus two glitches, and the stream goes on; the price is that an
// isolated sample between two real gaps is dropped too, and a stream whose every interval exceeds max_jump loses
// every sample: max_jump must exceed the stream's period.)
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
      if (s.t > held_->t && s.t - held_->t <= max_jump_) {  // the stream goes on from it: the jump was real
        const Sample h = *held_;
        held_.reset();
        pass(h);
        pass(s);
        return Verdict::ConfirmedGap;
      }
      glitch_ = held_->t;  // from before it, or jumping again: its stamp was wrong
      held_.reset();
      v = Verdict::DroppedGlitch;
    }
    if (last && s.t - *last > max_jump_) {
      held_ = s;
      return v == Verdict::Pass ? Verdict::Held : v;
    }
    pass(s);
    return v;
  }

  // The end of the stream: a sample still held cannot be judged any more. It is dropped (a real last sample after
  // a gap costs one sample; a glitch passed on would be integrated over its whole jump). Returns its time.
  std::optional<double> flush() {
    std::optional<double> t;
    if (held_) t = held_->t;
    held_.reset();
    return t;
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
