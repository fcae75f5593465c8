# Command authentication (docs/HIL.md "Security"): HMAC-SHA256 (OpenSSL libcrypto), key
# files, replay counters, the [security] table. Non-RT code only.
add_library(svoc_security STATIC auth.cpp auth_config.cpp)
target_link_libraries(svoc_security PUBLIC svoc_config svoc_lcm_url PRIVATE OpenSSL::Crypto)
svoc_target_options(svoc_security)
