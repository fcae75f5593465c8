# Command authentication (docs/HIL.md "Security"): HMAC-SHA256 vectors, sign / verify, replay, key files (unit).
svoc_add_test(test_auth LABELS unit SOURCES test_auth.cpp LIBS svoc_security svoc_lcm_types)
