"""flutterquell: flutter suppression of composite panels with PZT patches (design, firmware, verification)."""
