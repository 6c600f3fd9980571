"""furl_twin.cli"""
