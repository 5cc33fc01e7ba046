// Fixture of the layer check: methods/ may include bench/metrics/ only.
#include "bench/metrics/foot_contact.h"
#include "bench/tables/generation_table.h"
