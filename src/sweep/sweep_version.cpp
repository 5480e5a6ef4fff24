namespace softdeca::sweep { const char* version() { return "0.1.0"; } }
