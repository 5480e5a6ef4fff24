# Label stability: the quick hard cases of fem/stability.hpp (docs/stability.md) on the template
# at level 3, one layer per tissue; the full set at production resolution is `softdeca study
# stability`.
softdeca_add_test(NAME fem_stability SOURCES test_stability.cpp LIBS softdeca_fem LABELS stability TIMEOUT 300)
