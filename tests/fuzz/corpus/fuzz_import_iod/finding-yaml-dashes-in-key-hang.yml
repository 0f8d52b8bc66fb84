%YAML:1.tAML:on:
 _000li:01
.---fion:
 _0ML:01
.---fion:
 _000li:01
.---fion:
 _000lit--splitAML:U--#02.f