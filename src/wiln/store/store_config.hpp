#pragma once
// The `store:` configuration section (defaults and comments: config/wiln.yaml).
#include "wiln/core/config.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::store {

// Reads (and finish()es) the section; an absent section gives every default.
StoreOptions read_store_config(config::Section section);

}  // namespace wiln::store
