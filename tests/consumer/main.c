/* Uses the installed crbm from C: a backend by name, and an error from a bad one. */
#include <crbm/crbm.h>
#include <stdio.h>
#include <string.h>

int main(void) {
  crbm_backend* be = NULL;
  if (crbm_backend_from_env(&be) != CRBM_OK) {
    printf("error: %s\n", crbm_last_error());
    return 1;
  }
  crbm_backend* bad = NULL;
  const int refused = crbm_backend_create("nope", &bad) == CRBM_ERROR_BACKEND_LOAD &&
                      strstr(crbm_last_error(), "valid choices");
  printf("C consumer on %s; bad name refused: %s\n", crbm_backend_name(be), refused ? "yes" : "no");
  crbm_backend_free(be);
  return refused ? 0 : 1;
}
