namespace softdeca::fem { const char* version() { return "0.1.0"; } }
