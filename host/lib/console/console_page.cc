#include "host/lib/console/console_page.h"

namespace vsn {

const char* ConsolePage() {
  // $(GEN)/cpp/console_page.inc: host/web/console.html as a raw string (host/module.mk).
  static const char kPage[] =
#include "console_page.inc"
      ;
  return kPage;
}

}  // namespace vsn
