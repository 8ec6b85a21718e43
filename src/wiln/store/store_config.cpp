#include "wiln/store/store_config.hpp"

namespace wiln::store {

StoreOptions read_store_config(config::Section s) {
  StoreOptions o;
  o.compression_level = s.integer("compression_level", o.compression_level, 0, 9);
  o.synchronous_full = s.text("synchronous", o.synchronous_full ? "full" : "normal", {"full", "normal"}) == "full";
  o.busy_timeout = s.number("busy_timeout", o.busy_timeout, 0.0, 3600.0);
  s.finish();
  return o;
}

}  // namespace wiln::store
