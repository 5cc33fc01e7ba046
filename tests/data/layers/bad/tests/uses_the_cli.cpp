// Fixture of the layer check: nothing outside bench/cli/ includes bench/cli/.
#include "bench/cli/commands.h"
